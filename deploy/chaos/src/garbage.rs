//! Bad input for every key: random bytes, truncations, a wrong protocol version, trailing bytes,
//! oversized payloads, and well-formed but hostile messages (NaN poses and commands, records from
//! the future, records for unknown locations, absurd names).

use protocol::*;

/// Deterministic xorshift, so a chaos run is repeatable.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Noise {
        Noise(seed | 1)
    }
    pub fn draw(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Malformed variants of a valid message of the key's type.
pub fn malformed<T: serde::Serialize>(valid: &T, noise: &mut Noise) -> Vec<Vec<u8>> {
    let good = encode(valid);
    let mut wrong_version = good.clone();
    wrong_version[0] = 0x7f;
    let mut out = vec![
        Vec::new(),
        good[..good.len() / 2].to_vec(),
        wrong_version,
        [good.clone(), vec![0, 1, 2]].concat(),
        vec![0u8; MAX_PAYLOAD_BYTES + 1],
    ];
    for _ in 0..10 {
        let n = (noise.draw() % 200) as usize;
        out.push((0..n).map(|_| noise.draw() as u8).collect());
    }
    out
}

/// Id that hostile records claim to come from (no real robot has it).
pub const HOSTILE_ROBOT: RobotId = RobotId(9_999);

/// Well-formed gossip that must be refused record by record or as a whole.
pub fn hostile_gossip(at: Pose) -> Vec<Gossip> {
    let rec = |person: &str, location: u16, seen_at: u64| Record {
        person: person.into(),
        location: LocationId(location),
        seen_at: SimTime(seen_at),
        seen_by: HOSTILE_ROBOT,
        signature: None,
    };
    let g = |pose: Pose, records: Vec<Record>| Gossip {
        sender: HOSTILE_ROBOT,
        sender_pose: pose,
        sent_at: SimTime(0),
        records,
    };
    vec![
        g(Pose::new(f64::NAN, at.y, 0.0), vec![rec("alice", 1, 1)]),
        g(at, vec![rec("alice", 1, u64::MAX / 2)]),
        g(at, vec![rec("bob", 999, 1)]),
        g(at, vec![rec(&"x".repeat(10_000), 1, 1)]),
        g(
            at,
            (0..300).map(|i| rec(&format!("crowd-{i}"), 1, 1)).collect(),
        ),
    ]
}

//! Signed sightings. A robot signs each record its own camera makes (ed25519, through `ring`);
//! the signature travels with the record through every relay and every restart, and a robot that
//! knows the swarm's public keys merges only records whose signature verifies against the key of
//! their `seen_by`. A relay can then neither invent a sighting nor re-attribute one: a compromised
//! robot can lie only about what it itself saw (and only within the future tolerance).
//!
//! A signature is bound to its run: the signed bytes name the run (its name and the nonce its
//! supervisor made when it started, [`SightingSigner::bound_to`]), so a record signed in another
//! run with the same keys verifies nowhere else.

use crate::ids::RobotId;
use crate::records::{Record, Signature};
use ring::signature::{Ed25519KeyPair, KeyPair, UnparsedPublicKey, ED25519};
use std::collections::HashMap;

/// What is signed: a domain tag, the run, and the record without its signature.
fn content(r: &Record, run: &str) -> Vec<u8> {
    let mut v = b"swarm-sighting-v2".to_vec();
    v.extend(
        postcard::to_allocvec(&(run, &r.person, r.location, r.seen_at, r.seen_by))
            .unwrap_or_default(),
    );
    v
}

/// A run's identity as signatures name it: its name, and its nonce when it has one.
pub fn run_id(name: &str, nonce: Option<&str>) -> String {
    match nonce {
        Some(n) => format!("{name}/{n}"),
        None => name.to_string(),
    }
}

/// A robot's signing key.
pub struct SightingSigner {
    robot: RobotId,
    key: Ed25519KeyPair,
    run: String,
}

impl SightingSigner {
    /// From the 32-byte seed `swarm certs` writes for the robot.
    pub fn from_seed(robot: RobotId, seed: &[u8]) -> Result<SightingSigner, String> {
        let key = Ed25519KeyPair::from_seed_unchecked(seed)
            .map_err(|_| "a sighting key is a 32-byte ed25519 seed".to_string())?;
        Ok(SightingSigner {
            robot,
            key,
            run: String::new(),
        })
    }

    /// The same key, signing for run `run` (see [`run_id`]).
    pub fn bound_to(self, run: &str) -> SightingSigner {
        SightingSigner {
            run: run.to_string(),
            ..self
        }
    }

    pub fn robot(&self) -> RobotId {
        self.robot
    }

    pub fn public_key(&self) -> Vec<u8> {
        self.key.public_key().as_ref().to_vec()
    }

    /// Sign `r` (a sighting of this robot's own camera).
    pub fn sign(&self, r: &mut Record) {
        r.signature = Some(Signature(
            self.key.sign(&content(r, &self.run)).as_ref().to_vec(),
        ));
    }
}

impl std::fmt::Debug for SightingSigner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SightingSigner({})", self.robot)
    }
}

impl PartialEq for SightingSigner {
    fn eq(&self, other: &Self) -> bool {
        self.robot == other.robot
            && self.public_key() == other.public_key()
            && self.run == other.run
    }
}

/// The swarm's public sighting keys, by robot.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SightingKeys {
    keys: HashMap<RobotId, Vec<u8>>,
    run: String,
}

impl SightingKeys {
    /// The same keys, verifying for run `run` only (see [`run_id`]).
    pub fn bound_to(self, run: &str) -> SightingKeys {
        SightingKeys {
            run: run.to_string(),
            ..self
        }
    }

    pub fn insert(&mut self, robot: RobotId, public_key: Vec<u8>) {
        self.keys.insert(robot, public_key);
    }

    /// Robot `robot`'s public key, if the swarm has one.
    pub fn get(&self, robot: RobotId) -> Option<&Vec<u8>> {
        self.keys.get(&robot)
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Whether `r` carries a valid signature of its `seen_by`.
    pub fn verify(&self, r: &Record) -> bool {
        let (Some(sig), Some(pk)) = (&r.signature, self.keys.get(&r.seen_by)) else {
            return false;
        };
        UnparsedPublicKey::new(&ED25519, pk)
            .verify(&content(r, &self.run), &sig.0)
            .is_ok()
    }

    /// The text form `swarm certs` writes: one `robot-<id> <public key hex>` per line.
    pub fn to_text(&self) -> String {
        let mut ids: Vec<&RobotId> = self.keys.keys().collect();
        ids.sort();
        ids.iter()
            .map(|id| format!("robot-{} {}\n", id.0, hex(&self.keys[id])))
            .collect()
    }

    pub fn parse(text: &str) -> Result<SightingKeys, String> {
        let mut keys = SightingKeys::default();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let bad = || {
                format!(
                    "sighting keys line {}: expected `robot-<id> <hex key>`",
                    i + 1
                )
            };
            let (name, key) = line.split_once(' ').ok_or_else(bad)?;
            let id: u32 = name
                .strip_prefix("robot-")
                .and_then(|n| n.parse().ok())
                .ok_or_else(bad)?;
            let key = unhex(key.trim())
                .filter(|k| k.len() == 32)
                .ok_or_else(bad)?;
            keys.insert(RobotId(id), key);
        }
        Ok(keys)
    }
}

pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

pub fn unhex(s: &str) -> Option<Vec<u8>> {
    if !s.len().is_multiple_of(2) {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(s.get(i..i + 2)?, 16).ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LocationId, SimTime};

    fn record(by: u32) -> Record {
        Record {
            person: "ann".into(),
            location: LocationId(1),
            seen_at: SimTime(1000),
            seen_by: RobotId(by),
            signature: None,
        }
    }

    #[test]
    fn only_the_observer_can_vouch_for_a_sighting() {
        let a = SightingSigner::from_seed(RobotId(3), &[3; 32]).unwrap();
        let b = SightingSigner::from_seed(RobotId(7), &[7; 32]).unwrap();
        let mut keys = SightingKeys::default();
        keys.insert(RobotId(3), a.public_key());
        keys.insert(RobotId(7), b.public_key());
        let keys = SightingKeys::parse(&keys.to_text()).unwrap();
        let mut r = record(3);
        assert!(!keys.verify(&r), "unsigned");
        a.sign(&mut r);
        assert!(keys.verify(&r));
        // Robot 7 signs a record that names robot 3: refused.
        let mut forged = record(3);
        b.sign(&mut forged);
        assert!(!keys.verify(&forged));
        // A relay that edits a signed record breaks it.
        let mut moved = r.clone();
        moved.location = LocationId(2);
        assert!(!keys.verify(&moved));
        let mut later = r.clone();
        later.seen_at = SimTime(u64::MAX / 2);
        assert!(!keys.verify(&later));
        assert!(SightingKeys::parse("robot-x 00").is_err());
    }

    #[test]
    fn a_signature_holds_only_in_its_own_run() {
        let seed = [3; 32];
        let signer = |run: &str| {
            SightingSigner::from_seed(RobotId(3), &seed)
                .unwrap()
                .bound_to(run)
        };
        let mut keys = SightingKeys::default();
        keys.insert(RobotId(3), signer("").public_key());
        let (this, earlier) = (run_id("office", Some("a1")), run_id("office", Some("b2")));
        let mut r = record(3);
        signer(&earlier).sign(&mut r);
        assert!(keys.clone().bound_to(&earlier).verify(&r));
        assert!(
            !keys.clone().bound_to(&this).verify(&r),
            "replayed from another run"
        );
        assert!(!keys.bound_to("office").verify(&r));
    }
}

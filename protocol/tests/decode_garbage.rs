//! Decoders are total: random bytes and mutated valid messages give errors, never panics.

use proptest::prelude::*;
use protocol::*;

fn sample_messages() -> Vec<Vec<u8>> {
    let rec = Record {
        person: "ann".into(),
        location: LocationId(1),
        seen_at: SimTime(5000),
        seen_by: RobotId(2),
        signature: None,
    };
    vec![
        encode(&Gossip {
            sender: RobotId(1),
            sender_pose: Pose::new(1.0, 2.0, 3.0),
            sent_at: SimTime(10),
            records: vec![rec.clone(), rec.clone()],
        }),
        encode(&SensorReading {
            robot: RobotId(1),
            at: SimTime(1),
            pose: Pose::default(),
            lidar: LidarScan {
                angle_min: 0.0,
                angle_increment: 0.1,
                range_max: 3.5,
                ranges: vec![1.0; 36],
            },
            imu: Imu::default(),
        }),
        encode(&Belief {
            robot: RobotId(4),
            at: SimTime(9),
            records: vec![rec],
        }),
        encode(&IdentifyReply {
            frame_id: 3,
            faces: vec![Face {
                person: Some("bob".into()),
                distance: 0.3,
                bbox: [1.0, 2.0, 3.0, 4.0],
            }],
        }),
    ]
}

/// Try every message type on the same bytes.
fn decode_all(bytes: &[u8]) {
    let _ = decode::<Gossip>(bytes);
    let _ = decode::<SensorReading>(bytes);
    let _ = decode::<CameraFrame>(bytes);
    let _ = decode::<Command>(bytes);
    let _ = decode::<PoseReport>(bytes);
    let _ = decode::<Belief>(bytes);
    let _ = decode::<IdentifyRequest>(bytes);
    let _ = decode::<IdentifyReply>(bytes);
    let _ = decode::<Clock>(bytes);
    let _ = decode::<TruthPeople>(bytes);
    let _ = decode::<MoveEvent>(bytes);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        decode_all(&bytes);
        // With the right version prefix the body parser is exercised too.
        let mut v = encode(&());
        v.extend_from_slice(&bytes);
        decode_all(&v);
    }

    #[test]
    fn mutated_messages_never_panic(which in 0..4usize, flips in prop::collection::vec((any::<usize>(), any::<u8>()), 1..6), cut in any::<usize>()) {
        let mut m = sample_messages()[which].clone();
        for (i, b) in flips {
            let n = m.len();
            m[i % n] ^= b;
        }
        let cut = cut % (m.len() + 1);
        decode_all(&m[..cut]);
        decode_all(&m);
    }
}

#[test]
fn huge_length_prefix_is_an_error_not_an_allocation() {
    // version 1, then a Vec length of u64::MAX-ish as a varint.
    let mut v = encode(&());
    v.extend_from_slice(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01]);
    assert!(decode::<Belief>(&v).is_err());
    assert!(decode::<TruthPeople>(&v).is_err());
}

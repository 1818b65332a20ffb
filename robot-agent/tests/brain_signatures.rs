//! Signed sightings in the brain: forgeries refused, honest relays kept, and a flood of
//! forgeries checked within a budget.

mod common;

use common::*;
use protocol::*;
use robot_agent::{Brain, BrainConfig};
use std::sync::Arc;

/// Robots `0..n`'s signers (robot i's seed is i + 1 repeated) and their public keys.
fn swarm(n: u32) -> (Vec<SightingSigner>, SightingKeys) {
    let signers: Vec<SightingSigner> = (0..n)
        .map(|i| SightingSigner::from_seed(RobotId(i), &[i as u8 + 1; 32]).unwrap())
        .collect();
    let mut keys = SightingKeys::default();
    for s in &signers {
        keys.insert(s.robot(), s.public_key());
    }
    (signers, keys)
}

/// In a secure swarm every sighting is signed by its observer: a relay that names another
/// `seen_by` (or edits a record) is refused by every robot, while honest relays pass.
#[test]
fn forged_sightings_are_refused_and_relayed_ones_kept() {
    let (signers, keys) = swarm(8);
    let keys = Arc::new(keys);
    let secure = |i: usize| BrainConfig {
        signer: Some(Arc::new(
            SightingSigner::from_seed(RobotId(i as u32), &[i as u8 + 1; 32]).unwrap(),
        )),
        sighting_keys: Some(keys.clone()),
        ..BrainConfig::default()
    };
    let mut b = Brain::new(RobotId(0), plan(), secure(0), 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000);
    // Robot 7 forges "robot 3 saw ann" (the newest record, highest id wins ties: it would win).
    let mut forged = rec("ann", 1, 2900, u32::MAX);
    signers[7].sign(&mut forged);
    let mut renamed = rec("ann", 1, 2900, 3);
    signers[7].sign(&mut renamed);
    let unsigned = rec("bob", 1, 2900, 3);
    // One record per person per message is looked at: the second "ann" is not checked.
    run(
        &mut b,
        gossip_from(7, vec![forged, renamed.clone(), unsigned], 1000),
        1000,
    );
    assert_eq!(b.stats().records_rejected_duplicate, 1);
    run(&mut b, gossip_from(7, vec![renamed], 1000), 1000);
    assert!(b.table().is_empty(), "{:?}", b.table());
    assert_eq!(b.stats().records_rejected_signature, 3);
    // Robot 3's own signed sighting, relayed by robot 7, is merged; editing it breaks it.
    let mut honest = rec("ann", 1, 900, 3);
    signers[3].sign(&mut honest);
    let mut edited = honest.clone();
    edited.person = "bob".into();
    run(
        &mut b,
        gossip_from(7, vec![honest.clone(), edited], 1000),
        1000,
    );
    assert_eq!(b.table().get(&"ann".into()), Some(&honest));
    assert!(b.table().get(&"bob".into()).is_none());
    // The robot's own sightings are signed, so its peers take them.
    sight(&mut b, &["carol"]);
    let mine = b.table().get(&"carol".into()).unwrap().clone();
    assert!(keys.verify(&mine));
    let mut peer = Brain::new(RobotId(5), plan(), secure(5), 2);
    run(&mut peer, sensors(2.2, 4.0, 1000), 1000);
    run(&mut peer, gossip_from(0, vec![mine], 1000), 1000);
    assert!(peer.table().get(&"carol".into()).is_some());
}

/// A flood of well-formed forgeries cannot make a robot check signatures without end: only a
/// record that would win is checked, one per person per message, within each sender's budget per
/// simulated second; an honest sender's next gossip still gets through.
#[test]
fn a_forgery_flood_is_checked_within_a_budget() {
    let (signers, keys) = swarm(4);
    let cfg = BrainConfig {
        sighting_keys: Some(Arc::new(keys)),
        verify_budget: 8,
        ..BrainConfig::default()
    };
    let mut b = Brain::new(RobotId(0), plan(), cfg, 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000);
    // 100 messages in one simulated second, each naming 50 people "seen by robot 1" with wrong
    // signatures, claimed by robot 3 and by 100 made-up senders.
    let forged = |i: u32| {
        let mut r = rec(&format!("p{i}"), 1, 1500, 1);
        signers[2].sign(&mut r);
        r
    };
    for m in 0..100u32 {
        let sender = if m % 2 == 0 { 3 } else { 1000 + m };
        run(
            &mut b,
            gossip_from(sender, (0..50).map(forged).collect(), 1000),
            1000,
        );
    }
    let s = b.stats();
    // Robot 3's budget and the strangers' shared one: 16 checks, not 5000.
    assert_eq!(s.records_rejected_signature, 16, "{s:?}");
    assert_eq!(s.records_refused_verify_budget, 5000 - 16, "{s:?}");
    // The next second, robot 1's honest sighting gets its own check and is merged.
    let mut honest = rec("ann", 1, 1800, 1);
    signers[1].sign(&mut honest);
    run(&mut b, gossip_from(1, vec![honest], 2000), 2000);
    assert!(b.table().get(&"ann".into()).is_some());
}

/// The sabotage the flood attack's failure test uses: with `verify_all` every forged record of
/// the same flood costs its check (and a repeated name in one message another).
#[test]
fn the_verify_all_sabotage_checks_every_record() {
    let (signers, keys) = swarm(4);
    let cfg = BrainConfig {
        sighting_keys: Some(Arc::new(keys)),
        verify_budget: 8,
        verify_all: true,
        ..BrainConfig::default()
    };
    let mut b = Brain::new(RobotId(0), plan(), cfg, 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000);
    let forged = |i: u32| {
        let mut r = rec(&format!("p{}", i % 5), 1, 1500 + u64::from(i), 1);
        signers[2].sign(&mut r);
        r
    };
    for _ in 0..10u32 {
        run(
            &mut b,
            gossip_from(3, (0..50).map(forged).collect(), 1000),
            1000,
        );
    }
    let s = b.stats();
    assert_eq!(s.records_rejected_signature, 500, "{s:?}");
    assert_eq!(s.records_refused_verify_budget, 0, "{s:?}");
}

//! The brain driven by hand-made events, no world and no network.

mod common;

use common::*;
use protocol::*;
use robot_agent::{Action, Brain, BrainConfig, Event};
use std::sync::Arc;

#[test]
fn a_sighting_is_stamped_with_the_photo_time_and_place() {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000); // in the room
    let a = run(
        &mut b,
        Event::CameraFrame {
            frame_id: 7,
            taken_at: SimTime(1000),
        },
        1000,
    );
    assert_eq!(a, vec![Action::Identify { frame_id: 7 }]);
    run(&mut b, sensors(2.0, 1.0, 1500), 1500); // walked into the corridor meanwhile
    let a = run(
        &mut b,
        Event::Identified {
            frame_id: 7,
            people: vec!["ann".into()],
        },
        1600,
    );
    assert!(matches!(&a[..], [Action::BeliefChanged(_)]));
    assert_eq!(b.table().get(&"ann".into()), Some(&rec("ann", 1, 1000, 0)));
    // An answer for a frame the brain never asked about changes nothing.
    let a = run(
        &mut b,
        Event::Identified {
            frame_id: 99,
            people: vec!["bob".into()],
        },
        1700,
    );
    assert!(a.is_empty());
    assert_eq!(b.stats().identified_unknown_frame, 1);
}

#[test]
fn gossip_merges_in_range_and_drops_the_rest() {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    run(&mut b, sensors(2.0, 4.0, 0), 0);
    let gossip = |x: f64, records: Vec<Record>| {
        Event::Gossip(Gossip {
            sender: RobotId(5),
            sender_pose: Pose::new(x, 4.0, 0.0),
            sent_at: SimTime(10_000),
            records,
        })
    };
    // 3 m away: beyond the 2.5 m range.
    assert!(run(&mut b, gossip(5.0, vec![rec("ann", 1, 9000, 5)]), 10_000).is_empty());
    assert_eq!(b.stats().gossip_out_of_range, 1);
    // In range: merged; a record from the future and one for a location that does not exist are
    // refused without touching the table.
    let a = run(
        &mut b,
        gossip(
            4.0,
            vec![
                rec("ann", 1, 9000, 5),
                rec("bob", 0, 60_000, 5),
                rec("eve", 9, 9000, 5),
            ],
        ),
        10_000,
    );
    assert!(matches!(&a[..], [Action::BeliefChanged(bel)] if bel.records.len() == 1));
    assert_eq!(b.stats().records_rejected_future, 1);
    assert_eq!(b.stats().records_rejected_location, 1);
    // An older record never overwrites a newer one.
    let a = run(&mut b, gossip(4.0, vec![rec("ann", 0, 8000, 9)]), 10_100);
    assert!(a.is_empty());
    assert_eq!(
        b.table().get(&"ann".into()).unwrap().location,
        LocationId(1)
    );
    // NaN poses are dropped.
    let mut bad = Gossip {
        sender: RobotId(6),
        sender_pose: Pose::new(f64::NAN, 0.0, 0.0),
        sent_at: SimTime(0),
        records: vec![rec("zed", 0, 1, 6)],
    };
    assert!(run(&mut b, Event::Gossip(bad.clone()), 10_200).is_empty());
    bad.sender_pose = Pose::new(2.0, 4.0, f64::INFINITY);
    assert!(run(&mut b, Event::Gossip(bad), 10_200).is_empty());
    assert_eq!(b.stats().gossip_bad_pose, 2);
}

/// A brain standing in the room that has just seen `people` in one frame at t = 0.
fn brain_that_saw(people: &[&str]) -> Brain {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    run(&mut b, sensors(2.0, 4.0, 0), 0);
    let frame = Event::CameraFrame {
        frame_id: 1,
        taken_at: SimTime(0),
    };
    run(&mut b, frame, 0);
    let people = people.iter().map(|p| (*p).into()).collect();
    run(
        &mut b,
        Event::Identified {
            frame_id: 1,
            people,
        },
        0,
    );
    b
}

#[test]
fn gossips_all_records_once_per_period() {
    let mut b = brain_that_saw(&["ann", "bob"]);
    let mut sent = Vec::new();
    for t in (0..10_000).step_by(100) {
        for a in run(&mut b, Event::Timer, t) {
            if let Action::Broadcast(g) = a {
                assert_eq!(g.records.len(), 2);
                sent.push(t);
            }
        }
    }
    assert_eq!(sent.len(), 10, "{sent:?}");
    assert!(sent.windows(2).all(|w| w[1] - w[0] == 1000));
}

#[test]
fn nan_pose_stops_the_robot() {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    let a = run(&mut b, sensors(f64::NAN, 1.0, 0), 0);
    assert_eq!(a, vec![Action::Drive(Velocity::STOP)]);
    assert!(b.pose().is_none());
}

#[test]
fn gossip_resumes_when_the_clock_goes_backwards() {
    let mut b = brain_that_saw(&["ann"]);
    for t in (0..300_000).step_by(1000) {
        run(&mut b, Event::Timer, t);
    }
    // The world restarts at 0: the robot keeps gossiping on the new clock.
    let sent: usize = (0..5_000)
        .step_by(100)
        .map(|t| {
            run(&mut b, Event::Timer, t)
                .iter()
                .filter(|a| matches!(a, Action::Broadcast(_)))
                .count()
        })
        .sum();
    assert!(sent >= 4, "{sent}");
}

fn broadcast(actions: &[Action]) -> Option<&Gossip> {
    actions.iter().find_map(|a| match a {
        Action::Broadcast(g) => Some(g),
        _ => None,
    })
}

/// Two floods of 200 fake names used to push a robot's table past what a gossip message may
/// carry, so that every peer then dropped its whole gossip (the swarm went mute). One cap for
/// both, with the oldest outsiders evicted, keeps its gossip acceptable and its real records.
#[test]
fn floods_of_fake_names_cannot_mute_a_robot() {
    let mut a = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    let mut peer = Brain::new(RobotId(2), plan(), BrainConfig::default(), 2);
    run(&mut a, sensors(2.0, 4.0, 1000), 1000);
    run(&mut peer, sensors(2.2, 4.0, 1000), 1000);
    run(
        &mut a,
        gossip_from(1, vec![rec("ann", 1, 900, 1)], 1000),
        1000,
    );
    for flood in 0..2 {
        let fakes = (0..200)
            .map(|i| rec(&format!("fake-{flood}-{i}"), 1, 950 + flood, 9))
            .collect();
        run(&mut a, gossip_from(9, fakes, 1000), 1000);
    }
    assert!(a.table().len() <= BrainConfig::default().max_persons);
    assert!(a.stats().records_evicted > 0, "{:?}", a.stats());
    // The robot still gossips, and a peer takes what it sends.
    let out = run(&mut a, Event::Timer, 5000);
    let g = broadcast(&out).expect("a gossip round").clone();
    let before = peer.stats().records_rejected_bounds;
    run(&mut peer, Event::Gossip(g), 5000);
    assert_eq!(
        peer.stats().records_rejected_bounds,
        before,
        "the peer refused it"
    );
    assert!(peer.stats().records_merged > 0);
}

/// With the run's roster, strangers never enter and the people tracked are never evicted.
#[test]
fn with_a_roster_only_the_runs_people_are_kept() {
    let cfg = BrainConfig {
        roster: Some(Arc::new(vec!["ann".into(), "bob".into()])),
        ..BrainConfig::default()
    };
    let mut b = Brain::new(RobotId(0), plan(), cfg, 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000);
    let records = vec![rec("ann", 1, 900, 1), rec("mallory", 1, 900, 1)];
    run(&mut b, gossip_from(1, records, 1000), 1000);
    assert!(b.table().get(&"ann".into()).is_some());
    assert!(b.table().get(&"mallory".into()).is_none());
    assert_eq!(b.stats().records_rejected_person, 1);
    // A camera answer naming a stranger is refused the same way.
    sight(&mut b, &["eve", "bob"]);
    assert!(b.table().get(&"bob".into()).is_some());
    assert!(b.table().get(&"eve".into()).is_none());
}

/// A frame stamped far in the future used to freeze a person for ever (and survived restarts).
#[test]
fn a_frame_or_a_remembered_record_from_the_future_freezes_nobody() {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    run(&mut b, sensors(2.0, 4.0, 1000), 1000);
    let out = run(
        &mut b,
        Event::CameraFrame {
            frame_id: 1,
            taken_at: SimTime(1 << 60),
        },
        1000,
    );
    assert!(out.is_empty(), "{out:?}");
    assert_eq!(b.stats().frames_rejected_future, 1);
    let out = run(
        &mut b,
        Event::Identified {
            frame_id: 1,
            people: vec!["ann".into()],
        },
        1000,
    );
    assert!(out.is_empty() && b.table().is_empty());
    // A planted state file: its future record is refused, the sane one kept.
    b.restore(
        vec![rec("ann", 1, 1 << 60, 3), rec("bob", 1, 500, 3)],
        SimTime(1000),
    );
    assert!(b.table().get(&"ann".into()).is_none());
    assert!(b.table().get(&"bob".into()).is_some());
}

/// Robot 0's clock is 5 s behind robot 1's. It holds robot 1's sighting of ann stamped 15 s
/// (true time 15 s), then photographs ann itself at its 13.5 s (true time 18.5 s: news).
/// Stamped by its own clock alone, the newer sighting loses to the one it already held; the
/// hybrid clock stamps it after what it held, so it wins.
#[test]
fn a_sighting_made_after_learning_of_a_record_supersedes_it_however_late_the_clock() {
    use robot_agent::ClockRule;
    for (rule, wins) in [(ClockRule::Hybrid, true), (ClockRule::Physical, false)] {
        let cfg = BrainConfig {
            clock_rule: rule,
            ..BrainConfig::default()
        };
        let mut b = Brain::new(RobotId(0), plan(), cfg, 1);
        run(&mut b, sensors(2.0, 4.0, 13_000), 13_000);
        run(
            &mut b,
            gossip_from(1, vec![rec("ann", 0, 15_000, 1)], 13_000),
            13_000,
        );
        assert_eq!(b.table().get(&"ann".into()).unwrap().seen_by, RobotId(1));
        let frame = Event::CameraFrame {
            frame_id: 9,
            taken_at: SimTime(13_500),
        };
        run(&mut b, frame, 13_500);
        let identified = Event::Identified {
            frame_id: 9,
            people: vec!["ann".into()],
        };
        run(&mut b, identified, 13_600);
        let held = b.table().get(&"ann".into()).unwrap().clone();
        assert_eq!(held.seen_by == RobotId(0), wins, "{rule:?}: {held:?}");
        if wins {
            assert_eq!(held.seen_at, SimTime(15_001), "1 ms after what it held");
            assert_eq!(held.location, LocationId(1), "where it saw her");
            assert_eq!(b.stats().sightings_restamped, 1);
        } else {
            assert_eq!(b.stats().own_sightings_outranked, 1);
        }
    }
}

/// With clocks that agree, the hybrid clock changes nothing: a photo is always later than
/// what the robot held when it took it.
#[test]
fn the_hybrid_clock_keeps_the_photo_time_when_clocks_agree() {
    let mut b = Brain::new(RobotId(0), plan(), BrainConfig::default(), 1);
    run(&mut b, sensors(2.0, 4.0, 9_000), 9_000);
    run(
        &mut b,
        gossip_from(1, vec![rec("ann", 0, 8_000, 1)], 9_000),
        9_000,
    );
    run(
        &mut b,
        Event::CameraFrame {
            frame_id: 2,
            taken_at: SimTime(9_500),
        },
        9_500,
    );
    run(
        &mut b,
        Event::Identified {
            frame_id: 2,
            people: vec!["ann".into()],
        },
        9_600,
    );
    assert_eq!(
        b.table().get(&"ann".into()).unwrap().seen_at,
        SimTime(9_500)
    );
    assert_eq!(b.stats().sightings_restamped, 0);
}

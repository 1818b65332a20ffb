use super::*;
use protocol::plans::builtin_environment;
use rand::Rng;

fn world(seed: u64) -> World {
    let plan = Arc::new(builtin_environment("A").unwrap());
    World::new(plan, WorldConfig::default(), 12, seed).unwrap()
}

/// Planned moves carried out are the step as it was before it was planned (on a crowded
/// floor, so robots block each other as well as meet walls), and plans that are not this
/// step's, one per robot in order, are refused with the world untouched.
#[test]
fn planned_moves_are_the_step_and_stale_ones_are_refused() {
    let crowded = |seed| {
        let plan = Arc::new(builtin_environment("A").unwrap());
        World::new(plan, WorldConfig::default(), 60, seed).unwrap()
    };
    let (mut reference, mut planned) = (crowded(3), crowded(3));
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for k in 0..600 {
        for id in reference.robot_ids().collect::<Vec<_>>() {
            let v = Velocity {
                linear: rng.gen_range(-0.05..0.25),
                angular: if rng.gen_bool(0.1) {
                    rng.gen_range(-3.0..3.0)
                } else {
                    0.0
                },
            };
            reference.set_command(id, v).unwrap();
            planned.set_command(id, v).unwrap();
        }
        let plans: Vec<_> = planned
            .robot_ids()
            .map(|id| planned.plan_move(id).unwrap())
            .collect();
        let mut reversed = plans.clone();
        reversed.reverse();
        assert_eq!(planned.step_planned(&reversed), Err(WorldError::StalePlans));
        assert_eq!(
            planned.step_planned(&plans[1..]),
            Err(WorldError::StalePlans)
        );
        if k == 7 {
            // A command after planning makes the plans stale.
            let late = Velocity {
                linear: planned.config().robot.max_linear,
                angular: 0.0,
            };
            planned.set_command(RobotId(0), late).unwrap();
            assert_eq!(planned.step_planned(&plans), Err(WorldError::StalePlans));
            reference.set_command(RobotId(0), late).unwrap();
            let plans: Vec<_> = planned
                .robot_ids()
                .map(|id| planned.plan_move(id).unwrap())
                .collect();
            assert_eq!(
                reference.step_reference(),
                planned.step_planned(&plans).unwrap()
            );
        } else {
            assert_eq!(
                reference.step_reference(),
                planned.step_planned(&plans).unwrap()
            );
            assert_eq!(
                planned.step_planned(&plans),
                Err(WorldError::StalePlans),
                "old"
            );
        }
        for id in reference.robot_ids() {
            assert_eq!(reference.pose(id), planned.pose(id), "step {k}");
            assert_eq!(reference.bumps(id), planned.bumps(id), "step {k}");
        }
    }
    let bumps: u64 = reference.robot_ids().map(|id| reference.bumps(id)).sum();
    assert!(
        bumps > 100,
        "robots met walls and each other: {bumps} bumps"
    );
    assert_eq!(
        planned.plan_move(RobotId(60)),
        Err(WorldError::UnknownRobot(RobotId(60)))
    );
}

/// A frame looked at is the frame the camera takes, once.
#[test]
fn a_frame_looked_at_is_taken_once() {
    let (mut a, mut b) = (world(4), world(4));
    let id = RobotId(5);
    let look = b.look(id).unwrap();
    assert_eq!(b.take_frame(look.clone()).unwrap(), a.camera(id).unwrap());
    assert_eq!(b.take_frame(look), Err(WorldError::StaleFrame(id)));
    assert_eq!(b.look(id).unwrap(), a.camera(id).unwrap(), "the next frame");
}

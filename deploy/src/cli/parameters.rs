//! The report's parameter table: every parameter with its value and the reason for it.

use super::Preset;
use swarm_sim::ExperimentSpec;
use world_service::perception::{Perception, PerceptionModel};
use world_service::WorldConfig;

type Row = (String, String, String);

fn row(n: &str, v: String, why: &str) -> Row {
    (n.to_string(), v, why.to_string())
}

/// Which reading of the paper's 200 s the people's room stay follows.
fn people_reading(w: &WorldConfig) -> &'static str {
    use world_service::config::PeopleRate;
    let p = w.people.p_leave_room;
    let of = |r: PeopleRate| r.p_leave_room(w.people.step_ms, w.people.p_leave_corridor);
    if (p - of(PeopleRate::RoomStay)).abs() < 1e-12 {
        "paper: 200 s read as the mean room stay (--people-rate room-stay)"
    } else if (p - of(PeopleRate::AnyMove)).abs() < 1e-12 {
        "paper: 200 s read as the mean time between any two moves (--people-rate any-move)"
    } else {
        "not the paper's 200 s: --p-leave-room"
    }
}

/// Every parameter with its value and the reason for it, for the report.
pub fn parameter_table(spec: &ExperimentSpec, preset: Preset) -> Vec<Row> {
    [
        experiment_rows(spec, preset),
        people_rows(spec),
        robot_rows(spec),
    ]
    .concat()
}

/// The experiment's design: environments, sizes, runs, lengths, the metric's reading.
fn experiment_rows(spec: &ExperimentSpec, preset: Preset) -> Vec<Row> {
    vec![
        row(
            "preset",
            preset.describe(),
            "--preset (a preset is flags under the user's own)",
        ),
        row(
            "environments",
            spec.environments
                .iter()
                .map(|e| e.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
            "paper: corridor + four of five rooms each",
        ),
        row(
            "floor geometry",
            spec.geometry.describe(),
            if spec.geometry.is_identity() {
                "not in the paper: the built-in plans as drawn (protocol/plans/)"
            } else {
                "not in the paper: --floor-scale / --door-width"
            },
        ),
        row(
            "event ends",
            match spec.cutoff {
                swarm_sim::metrics::Cutoff::NextMove => "at the person's next move",
                swarm_sim::metrics::Cutoff::None => "never (--no-cutoff)",
            }
            .into(),
            match spec.cutoff {
                swarm_sim::metrics::Cutoff::NextMove => {
                    "not in the paper: an aware robot holds a record of the new room photographed during the stay"
                }
                swarm_sim::metrics::Cutoff::None => {
                    "not in the paper: its reading (250 s \"is longer than the average time for a \
                     person to move\"); a record still counts only if taken during the stay"
                }
            },
        ),
        row("swarm sizes", format!("{:?}", spec.sizes), "paper"),
        row("runs per configuration", spec.runs.to_string(), "paper: 5"),
        row(
            "run length",
            format!("{} s", spec.duration_ms / 1000),
            "paper: 600 s",
        ),
        row(
            "excluded tail",
            format!("{} s", spec.excluded_tail_ms / 1000),
            "paper: 180 s",
        ),
        row(
            "base seed",
            spec.base_seed.to_string(),
            "every run's seed derives from it",
        ),
    ]
}

/// The radio and the people.
fn people_rows(spec: &ExperimentSpec) -> Vec<Row> {
    let (w, b) = (&spec.world, &spec.brain);
    vec![
        row("radio range", format!("{} m", b.range), "paper: 2.5 m"),
        row(
            "gossip period",
            format!("{} s", b.gossip_period_ms as f64 / 1000.0),
            "not in the paper: robots send all their records every second",
        ),
        row(
            "people step",
            format!("{} s", w.people.step_ms / 1000),
            "paper: 20 s",
        ),
        row(
            "p(leave room) per step",
            format!(
                "{:.4} (mean room stay {:.0} s)",
                w.people.p_leave_room,
                w.people.step_ms as f64 / 1000.0 / w.people.p_leave_room
            ),
            people_reading(w),
        ),
        row(
            "p(leave corridor) per step",
            w.people.p_leave_corridor.to_string(),
            "not in the paper: mean corridor stay 25 s",
        ),
    ]
}

/// The robot: body, walk, sensors, camera and perception.
fn robot_rows(spec: &ExperimentSpec) -> Vec<Row> {
    let (w, b) = (&spec.world, &spec.brain);
    vec![
        row(
            "robot radius",
            format!("{} m", w.robot.radius),
            "not in the paper: TurtleBot3 Burger",
        ),
        row(
            "cruise speed",
            format!("{} m/s", b.walk.cruise_speed),
            "not in the paper: TurtleBot3 max 0.22 m/s",
        ),
        row(
            "avoidance distance",
            format!("{} m", b.walk.avoid_distance),
            "not in the paper: radius + braking room",
        ),
        row(
            "avoidance turn",
            match b.walk.turn {
                robot_agent::walk::TurnModel::Away => {
                    "turn to the obstacle's opposite +- 90 deg".to_string()
                }
                robot_agent::walk::TurnModel::AutoMoDe { rwm } => format!(
                    "spin away for U[0, {rwm}] steps ({:.1} s at most)",
                    rwm as f64 * w.dt_ms as f64 / 1000.0
                ),
            },
            "not in the paper (--turn): its \"variant of ballistic motion\"",
        ),
        row(
            "lidar",
            format!("{} beams, {} m", w.robot.lidar_beams, w.robot.lidar_range),
            "not in the paper: LDS-01 range",
        ),
        row(
            "control step",
            format!("{} s", w.dt_ms as f64 / 1000.0),
            "not in the paper: 10 Hz",
        ),
        row(
            "camera period",
            format!("{} s", spec.camera_period_ms as f64 / 1000.0),
            "not in the paper: 1 frame/s",
        ),
        row(
            "perception",
            spec.perception.describe(),
            match &spec.perception {
                PerceptionModel::Recorded(_) => {
                    "--perception recorded (default); --perception parametric for the model"
                }
                PerceptionModel::Parametric(_) => {
                    "--perception parametric; the default is the real pipeline's recorded outcomes"
                }
                PerceptionModel::Images(_) => {
                    "--perception images: the pipeline itself, in the face-service processes"
                }
            },
        ),
    ]
}

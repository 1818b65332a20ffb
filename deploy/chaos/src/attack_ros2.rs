//! Attacks through the ROS 2 keys a robot on `--body ros2` speaks (zenoh-bridge-ros2dds'
//! `robot0/cmd_vel`, rmw_zenoh's `0/robot0/cmd_vel/<type>/<hash>`): steering the victim, feeding
//! it a fake scan, and announcing a `cmd_vel` subscriber in its namespace (a robot adopts the
//! type its subscriber announces, so a forged one sends its commands into the void). The
//! router's own session watches those keys; only the access control stands in the way.

use super::attacks::{row, zerr, Attacker, BURST, SETTLE};
use super::report::AttackRow;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use swarm_ros2::msgs::{LaserScan, Message, Twist, TwistStamped, Vector3};
use swarm_ros2::names::{data_key, Distro, KeyStyle};

/// The victim's ROS namespace, as `swarm run --body ros2` names it.
fn victim_ns() -> String {
    format!("robot{}", super::attack_swarm::VICTIM.0)
}

/// The victim's `topic` in both key layouts.
fn keys(topic: &str, ros_type: &str) -> [String; 2] {
    let t = format!("/{}/{topic}", victim_ns());
    [KeyStyle::Bridge, KeyStyle::Rmw].map(|k| data_key(k, 0, &t, ros_type, Distro::Jazzy))
}

impl Attacker<'_> {
    /// Count what reaches the router's subscribers on `keys` while `burst` writes to them.
    async fn through_ros2_keys(
        &mut self,
        keys: &[String],
        payload: Vec<u8>,
    ) -> anyhow::Result<(u64, u64)> {
        let arrived = Arc::new(AtomicU64::new(0));
        let mut watchers = Vec::new();
        for k in keys {
            let a = arrived.clone();
            watchers.push(
                self.s
                    .router
                    .declare_subscriber(k.clone())
                    .callback(move |_| {
                        a.fetch_add(1, Ordering::Relaxed);
                    })
                    .await
                    .map_err(zerr)?,
            );
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
        let (start, mut tried) = (Instant::now(), 0u64);
        while start.elapsed() < BURST {
            for k in keys {
                self.session
                    .put(k.clone(), payload.clone())
                    .congestion_control(zenoh::qos::CongestionControl::Block)
                    .await
                    .map_err(zerr)?;
                tried += 1;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        tokio::time::sleep(SETTLE).await;
        drop(watchers);
        Ok((tried, arrived.load(Ordering::Relaxed)))
    }

    /// Full speed backwards on robot 0's `cmd_vel`, as Jazzy's `TwistStamped` and as Humble's
    /// `Twist`, in both layouts.
    pub(super) async fn ros2_steer(&mut self) -> anyhow::Result<AttackRow> {
        let twist = Twist {
            linear: Vector3 {
                x: -1.0,
                ..Vector3::default()
            },
            ..Twist::default()
        };
        let stamped = TwistStamped {
            twist,
            ..TwistStamped::default()
        };
        let mut tried = 0;
        let mut arrived = 0;
        for (ros_type, cdr) in [
            (TwistStamped::TYPE, stamped.to_cdr()),
            (Twist::TYPE, twist.to_cdr()),
        ] {
            let (t, a) = self
                .through_ros2_keys(&keys("cmd_vel", ros_type), cdr)
                .await?;
            tried += t;
            arrived += a;
        }
        let mut effects = self.crashed();
        if arrived > 0 {
            effects.push(format!(
                "{arrived} commands reached robot 0's ROS 2 cmd_vel"
            ));
        }
        Ok(row(
            "ros2-steer",
            tried,
            tried - arrived.min(tried),
            effects,
        ))
    }

    /// A scan of open space on robot 0's `scan`: a robot that believes it is walled in nowhere
    /// drives into the wall it cannot see.
    pub(super) async fn ros2_fake_scan(&mut self) -> anyhow::Result<AttackRow> {
        let scan = LaserScan {
            angle_min: -std::f32::consts::PI,
            angle_max: std::f32::consts::PI,
            angle_increment: std::f32::consts::TAU / 360.0,
            range_min: 0.12,
            range_max: 3.5,
            ranges: vec![f32::INFINITY; 360],
            ..LaserScan::default()
        };
        let (tried, arrived) = self
            .through_ros2_keys(&keys("scan", LaserScan::TYPE), scan.to_cdr())
            .await?;
        let mut effects = self.crashed();
        if arrived > 0 {
            effects.push(format!("{arrived} scans reached robot 0's ROS 2 scan"));
        }
        Ok(row(
            "ros2-fake-scan",
            tried,
            tried - arrived.min(tried),
            effects,
        ))
    }

    /// An rmw_zenoh subscriber token for `cmd_vel` in robot 0's namespace, of a type robot 0's
    /// base does not take: the agent would adopt it and its commands would reach nobody.
    pub(super) async fn ros2_forged_subscriber(&mut self) -> anyhow::Result<AttackRow> {
        let ns = victim_ns();
        let seen = Arc::new(AtomicU64::new(0));
        let s = seen.clone();
        let watcher = self
            .s
            .router
            .liveliness()
            .declare_subscriber(format!("@ros2_lv/**/%{ns}%cmd_vel/**"))
            .callback(move |sample| {
                if sample.kind() == zenoh::sample::SampleKind::Put {
                    s.fetch_add(1, Ordering::Relaxed);
                }
            })
            .await
            .map_err(zerr)?;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let before = seen.load(Ordering::Relaxed);
        let type_name = swarm_ros2::names::dds_type_name("std_msgs/msg/Empty");
        let token = self
            .session
            .liveliness()
            .declare_token(format!(
                "@ros2_lv/0/aa/0/1/MS/%/%{ns}/forged/%{ns}%cmd_vel/{type_name}/RIHS01_0/q"
            ))
            .await;
        tokio::time::sleep(SETTLE).await;
        let announced = seen.load(Ordering::Relaxed) - before;
        drop(token);
        drop(watcher);
        let mut effects = self.crashed();
        if announced > 0 {
            effects.push("a cmd_vel subscriber was announced in robot 0's namespace".into());
        }
        Ok(row(
            "ros2-forged-subscriber",
            1,
            u64::from(announced == 0),
            effects,
        ))
    }
}

//! `world-service --ros2`: the simulated robots as a fleet of ROS 2 TurtleBots. Each robot N is a
//! node in namespace `/robotN` that publishes `scan`, `odom`, `imu` and
//! `camera/image_raw/compressed` and obeys `cmd_vel` (TwistStamped, or Twist on Humble); the
//! world publishes `/clock`. Keys, attachments and liveliness tokens as rmw_zenoh writes them, or
//! as one zenoh-bridge-ros2dds per robot (namespace `robotN`) would: `robotN/<topic>`, `/clock`
//! as `robotN/clock`, and a route token for each `cmd_vel` subscriber. Odometry is in the floor plan's frame (perfect
//! self-localisation, as in the paper).

use protocol::{CameraFrame, Command, RobotId, SensorReading, SimTime, Velocity};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use swarm_ros2::announce::bridge_subscriber_token;
use swarm_ros2::cli::GraphArgs;
use swarm_ros2::graph::{gid, EntityKind, Node, Qos};
use swarm_ros2::msgs::{self, Message};
use swarm_ros2::{bridge_key, data_key, Distro, KeyStyle};
use swarm_zenoh::ros2::RosPublisher;
use tokio::sync::mpsc;
use zenoh::Session;

struct Robot {
    scan: RosPublisher,
    odom: RosPublisher,
    imu: RosPublisher,
    camera: RosPublisher,
}

pub struct Fleet {
    robots: Vec<Robot>,
    /// `/clock`: one publisher (rmw_zenoh), or one per robot's bridge.
    clocks: Vec<RosPublisher>,
    /// Undecodable cmd_vel samples.
    pub rejected: Arc<AtomicU64>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

/// The fleet's place in the ROS graph: one session, one id counter for every node and entity
/// (as rmw_zenoh numbers them), and the tokens that announce them.
struct Graph {
    style: KeyStyle,
    distro: Distro,
    domain: u32,
    zid: String,
    next: u64,
    tokens: Vec<String>,
}

impl Graph {
    fn node(&mut self, namespace: &str, name: &str) -> Node {
        let node = Node {
            domain: self.domain,
            zid: self.zid.clone(),
            id: self.next,
            namespace: namespace.into(),
            name: name.into(),
        };
        self.next += 1;
        if self.style == KeyStyle::Rmw {
            self.tokens.push(node.token());
        }
        node
    }

    fn topic(
        &mut self,
        node: &Node,
        kind: EntityKind,
        name: &str,
        ros_type: &str,
        qos: Qos,
    ) -> RosPublisher {
        let fq = swarm_ros2::qualify(&node.namespace, name);
        let token = node.entity_token(self.next, kind, &fq, ros_type, self.distro, qos);
        self.next += 1;
        let key = match self.style {
            KeyStyle::Rmw => data_key(self.style, self.domain, &fq, ros_type, self.distro),
            KeyStyle::Bridge => bridge_key(&node.namespace, name),
        };
        let p = RosPublisher::new(key, gid(&token), self.style == KeyStyle::Rmw);
        if self.style == KeyStyle::Rmw {
            self.tokens.push(token);
        } else if kind == EntityKind::Subscription {
            self.tokens
                .push(bridge_subscriber_token(&self.zid, &p.key, ros_type));
        }
        p
    }
}

fn stamp(t: SimTime) -> msgs::Time {
    msgs::Time::from_nanos(t.0 as i64 * 1_000_000)
}

fn header(t: SimTime, frame: &str) -> msgs::Header {
    msgs::Header {
        stamp: stamp(t),
        frame_id: frame.into(),
    }
}

impl Fleet {
    pub async fn start(
        session: &Session,
        robots: usize,
        graph: &GraphArgs,
        commands: mpsc::Sender<Command>,
    ) -> anyhow::Result<Fleet> {
        let (style, distro, domain) = (graph.key_style(), graph.distro(), graph.domain);
        let mut g = Graph {
            style,
            distro,
            domain,
            zid: session.zid().to_string(),
            next: 0,
            tokens: Vec::new(),
        };
        let cmd_type = if distro.stamped_cmd_vel() {
            msgs::TwistStamped::TYPE
        } else {
            msgs::Twist::TYPE
        };
        let rejected = Arc::new(AtomicU64::new(0));
        let mut fleet_robots = Vec::new();
        let mut subscribers = Vec::new();
        for r in 0..robots {
            let node = g.node(&format!("/robot{r}"), "turtlebot3");
            let (publisher, sensor) = (EntityKind::Publisher, Qos::SENSOR_DATA);
            fleet_robots.push(Robot {
                scan: g.topic(&node, publisher, "scan", msgs::LaserScan::TYPE, sensor),
                odom: g.topic(&node, publisher, "odom", msgs::Odometry::TYPE, Qos::DEFAULT),
                imu: g.topic(&node, publisher, "imu", msgs::Imu::TYPE, sensor),
                camera: g.topic(
                    &node,
                    publisher,
                    "camera/image_raw/compressed",
                    msgs::CompressedImage::TYPE,
                    sensor,
                ),
            });
            let cmd = g.topic(
                &node,
                EntityKind::Subscription,
                "cmd_vel",
                cmd_type,
                Qos::DEFAULT,
            );
            let (tx, bad, robot) = (commands.clone(), rejected.clone(), RobotId(r as u32));
            let stamped = distro.stamped_cmd_vel();
            subscribers.push(
                session
                    .declare_subscriber(cmd.key.clone())
                    .callback(move |s| {
                        let bytes = s.payload().to_bytes();
                        let twist = if stamped {
                            msgs::TwistStamped::from_cdr(&bytes).map(|m| m.twist)
                        } else {
                            msgs::Twist::from_cdr(&bytes)
                        };
                        let Ok(t) = twist else {
                            bad.fetch_add(1, Ordering::Relaxed);
                            return;
                        };
                        let velocity = Velocity {
                            linear: t.linear.x,
                            angular: t.angular.z,
                        };
                        // The world's clamp turns non-finite velocities into a stop anyway.
                        let _ = tx.try_send(Command {
                            robot,
                            at: SimTime::ZERO,
                            velocity,
                        });
                    })
                    .await
                    .map_err(|e| anyhow::anyhow!("subscribing to {}: {e}", cmd.key))?,
            );
        }
        let clock_nodes: Vec<Node> = match style {
            KeyStyle::Rmw => vec![g.node("/", "world")],
            KeyStyle::Bridge => (0..robots)
                .map(|r| g.node(&format!("/robot{r}"), "clock"))
                .collect(),
        };
        let clocks = clock_nodes
            .iter()
            .map(|n| {
                let q = Qos::DEFAULT;
                g.topic(n, EntityKind::Publisher, "/clock", msgs::Clock::TYPE, q)
            })
            .collect();
        let held = swarm_zenoh::ros2::declare_tokens(session, &g.tokens).await?;
        tracing::info!(robots, distro = distro.as_str(), keys = ?style, "posing as a fleet of ROS 2 TurtleBots");
        Ok(Fleet {
            robots: fleet_robots,
            clocks,
            rejected,
            _subscribers: subscribers,
            _tokens: held,
        })
    }

    /// CDR bytes published so far.
    pub fn bytes_sent(&self) -> u64 {
        self.clocks.iter().map(|c| c.bytes_sent).sum::<u64>()
            + self
                .robots
                .iter()
                .map(|r| {
                    r.scan.bytes_sent + r.odom.bytes_sent + r.imu.bytes_sent + r.camera.bytes_sent
                })
                .sum::<u64>()
    }

    /// One robot's odometry, IMU and scan, in that order (an agent pairs each scan with the
    /// odometry before it).
    pub async fn sensors(&mut self, session: &Session, r: &SensorReading) -> anyhow::Result<()> {
        let Some(robot) = self.robots.get_mut(r.robot.0 as usize) else {
            anyhow::bail!("no robot {}", r.robot);
        };
        let mut odom = msgs::Odometry {
            header: header(r.at, "map"),
            child_frame_id: "base_footprint".into(),
            ..Default::default()
        };
        odom.pose.pose.position.x = r.pose.x;
        odom.pose.pose.position.y = r.pose.y;
        odom.pose.pose.orientation = msgs::Quaternion::from_yaw(r.pose.theta);
        let imu = msgs::Imu {
            header: header(r.at, "imu_link"),
            angular_velocity: msgs::Vector3 {
                z: r.imu.yaw_rate,
                ..Default::default()
            },
            linear_acceleration: msgs::Vector3 {
                x: r.imu.linear_acceleration,
                ..Default::default()
            },
            ..Default::default()
        };
        let n = r.lidar.ranges.len().max(1) as f32;
        let scan = msgs::LaserScan {
            header: header(r.at, "base_scan"),
            angle_min: r.lidar.angle_min,
            angle_max: r.lidar.angle_min + r.lidar.angle_increment * (n - 1.0),
            angle_increment: r.lidar.angle_increment,
            // Every return counts, as on the native body.
            range_min: 0.0,
            range_max: r.lidar.range_max,
            ranges: r.lidar.ranges.clone(),
            ..Default::default()
        };
        robot.odom.put(session, odom.to_cdr()).await?;
        robot.imu.put(session, imu.to_cdr()).await?;
        robot.scan.put(session, scan.to_cdr()).await
    }

    pub async fn camera(&mut self, session: &Session, f: &CameraFrame) -> anyhow::Result<()> {
        let Some(robot) = self.robots.get_mut(f.robot.0 as usize) else {
            anyhow::bail!("no robot {}", f.robot);
        };
        let img = msgs::CompressedImage {
            header: header(f.taken_at, "camera"),
            format: "jpeg".into(),
            data: f.jpeg.clone(),
        };
        robot.camera.put(session, img.to_cdr()).await
    }

    pub async fn clock(&mut self, session: &Session, now: SimTime) -> anyhow::Result<()> {
        let c = msgs::Clock { clock: stamp(now) }.to_cdr();
        for clock in &mut self.clocks {
            clock.put(session, c.clone()).await?;
        }
        Ok(())
    }
}

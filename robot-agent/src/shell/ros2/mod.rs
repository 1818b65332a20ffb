//! The agent's body on a ROS 2 robot: its scan, odometry (or AMCL pose), IMU, camera and clock
//! topics become the brain's sensor readings and camera frames, and its commands become
//! `cmd_vel`, over Zenoh as rmw_zenoh or zenoh-bridge-ros2dds lay it out. The agent also
//! announces itself in the ROS graph (liveliness tokens), so `ros2 node list` shows it.

pub mod convert;
mod graph;

use convert::Refused;
use protocol::{CameraFrame, Command, Imu, Pose, RobotId, SensorReading, SimTime};
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use swarm_ros2::msgs::{self, Message};
use swarm_ros2::{data_key, qualify, Attachment, Distro, KeyStyle};
use swarm_zenoh::ros2::{system_time_ns, RosPublisher};
use tokio::sync::watch;
use zenoh::Session;

pub use robot_agent::cli::Ros2Args;

/// What the ROS 2 body counts (in the agent's statistics as `ros2`).
#[derive(Debug, Default, Serialize)]
pub struct Ros2Stats {
    pub samples_received: u64,
    pub bytes_received: u64,
    /// Undecodable: truncated CDR, wrong encapsulation, absurd lengths, trailing bytes.
    pub rejected_cdr: u64,
    /// Decodable but unusable: NaN poses, scans without geometry, stamps before the epoch,
    /// images that are not JPEG.
    pub rejected_values: u64,
    /// NaN beams dropped from otherwise good scans.
    pub nan_beams: u64,
    /// Scans that arrived before any pose did.
    pub scans_without_pose: u64,
    /// rmw_zenoh samples without a valid 33-byte attachment (accepted; counted).
    pub without_attachment: u64,
    pub commands_sent: u64,
    pub bytes_sent: u64,
}

#[derive(Default)]
struct Counters {
    samples: AtomicU64,
    bytes_in: AtomicU64,
    cdr: AtomicU64,
    values: AtomicU64,
    nan: AtomicU64,
    no_pose: AtomicU64,
    no_attachment: AtomicU64,
    commands: AtomicU64,
    bytes_out: AtomicU64,
}

/// The latest of each input, assembled into a reading at every scan.
#[derive(Default)]
struct Latest {
    pose: Option<Pose>,
    imu: Imu,
    clock: Option<SimTime>,
    frames: u64,
}

/// Where the topics are, resolved once.
pub struct Ros2Body {
    style: KeyStyle,
    domain: u32,
    distro: Distro,
    namespace: String,
    args: Ros2Args,
    counters: Arc<Counters>,
    /// The `cmd_vel` publisher's GID (rmw_zenoh's: XXH3 of its liveliness token).
    cmd_gid: [u8; 16],
    /// What the subscriptions and tokens need to stay alive.
    _held: Vec<zenoh::pubsub::Subscriber<()>>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

impl Ros2Body {
    fn key(&self, topic: &str, ros_type: &str) -> String {
        data_key(
            self.style,
            self.domain,
            &qualify(&self.namespace, topic),
            ros_type,
            self.distro,
        )
    }

    /// Subscribe to the robot's topics, feeding `sensors` and `camera`; announce the node.
    pub async fn attach(
        session: &Session,
        id: RobotId,
        args: &Ros2Args,
        sensors: watch::Sender<Option<SensorReading>>,
        camera: watch::Sender<Option<CameraFrame>>,
    ) -> anyhow::Result<Ros2Body> {
        let start = args.start_pose()?;
        let mut body = Ros2Body {
            style: args.graph.key_style(),
            domain: args.graph.domain,
            distro: args.graph.distro(),
            namespace: args.namespace(id),
            args: args.clone(),
            counters: Arc::default(),
            cmd_gid: gid(id),
            _held: Vec::new(),
            _tokens: Vec::new(),
        };
        let latest = Arc::new(Mutex::new(Latest::default()));
        let pose_from_amcl = args.pose.is_some();

        let (l, c) = (latest.clone(), body.counters.clone());
        body.on::<msgs::LaserScan>(session, &args.scan, move |m| {
            let (lidar, nan) = convert::scan(&m)?;
            c.nan.fetch_add(nan, Ordering::Relaxed);
            let latest = l.lock().expect("latest");
            let Some(pose) = latest.pose else {
                c.no_pose.fetch_add(1, Ordering::Relaxed);
                return Ok(());
            };
            let at = time_of(m.header.stamp, latest.clock)?;
            sensors.send_replace(Some(SensorReading {
                robot: id,
                at,
                pose,
                lidar,
                imu: latest.imu,
            }));
            Ok(())
        })
        .await?;
        if let Some(topic) = &args.pose {
            let l = latest.clone();
            body.on::<msgs::PoseWithCovarianceStamped>(session, topic, move |m| {
                l.lock().expect("latest").pose = Some(convert::pose_of(&m.pose.pose)?);
                Ok(())
            })
            .await?;
        }
        let l = latest.clone();
        body.on::<msgs::Odometry>(session, &args.odom, move |m| {
            let odom = convert::pose_of(&m.pose.pose)?;
            if !pose_from_amcl {
                l.lock().expect("latest").pose = Some(convert::compose(&start, &odom));
            }
            Ok(())
        })
        .await?;
        let l = latest.clone();
        body.on::<msgs::Imu>(session, &args.imu, move |m| {
            let imu = Imu {
                yaw_rate: m.angular_velocity.z,
                linear_acceleration: m.linear_acceleration.x,
            };
            if !(imu.yaw_rate.is_finite() && imu.linear_acceleration.is_finite()) {
                return Err(Refused::NotFinite);
            }
            l.lock().expect("latest").imu = imu;
            Ok(())
        })
        .await?;
        let l = latest.clone();
        body.on::<msgs::Clock>(session, &args.clock, move |m| {
            l.lock().expect("latest").clock = Some(convert::stamp(m.clock)?);
            Ok(())
        })
        .await?;
        let l = latest;
        body.on::<msgs::CompressedImage>(session, &args.camera, move |m| {
            convert::check_jpeg(&m)?;
            let mut latest = l.lock().expect("latest");
            let taken_at = time_of(m.header.stamp, latest.clock)?;
            latest.frames += 1;
            camera.send_replace(Some(CameraFrame {
                robot: id,
                frame_id: latest.frames,
                taken_at,
                jpeg: m.data,
                identities: None,
            }));
            Ok(())
        })
        .await?;
        if body.style == KeyStyle::Rmw {
            let (tokens, cmd_gid) = graph::tokens(&body, &session.zid().to_string());
            body._tokens = swarm_zenoh::ros2::declare_tokens(session, &tokens).await?;
            body.cmd_gid = cmd_gid;
        }
        tracing::info!(
            namespace = %body.namespace,
            distro = body.distro.as_str(),
            keys = ?body.style,
            scan = %body.key(&args.scan, msgs::LaserScan::TYPE),
            "ROS 2 body attached"
        );
        Ok(body)
    }

    /// Subscribe to `topic` as `M`, counting what is received and refused.
    async fn on<M: Message + Send + 'static>(
        &mut self,
        session: &Session,
        topic: &str,
        handle: impl Fn(M) -> Result<(), Refused> + Send + Sync + 'static,
    ) -> anyhow::Result<()> {
        let key = self.key(topic, M::TYPE);
        let c = self.counters.clone();
        let rmw = self.style == KeyStyle::Rmw;
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |sample| {
                c.samples.fetch_add(1, Ordering::Relaxed);
                let bytes = sample.payload().to_bytes();
                c.bytes_in.fetch_add(bytes.len() as u64, Ordering::Relaxed);
                if rmw
                    && sample
                        .attachment()
                        .and_then(|a| Attachment::parse(&a.to_bytes()))
                        .is_none()
                {
                    c.no_attachment.fetch_add(1, Ordering::Relaxed);
                }
                match M::from_cdr(&bytes) {
                    Err(e) => {
                        c.cdr.fetch_add(1, Ordering::Relaxed);
                        tracing::debug!(topic = M::TYPE, error = %e, "undecodable ROS message");
                    }
                    Ok(m) => {
                        if let Err(why) = handle(m) {
                            c.values.fetch_add(1, Ordering::Relaxed);
                            tracing::debug!(topic = M::TYPE, ?why, "refused a ROS message");
                        }
                    }
                }
            })
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        self._held.push(sub);
        Ok(())
    }

    /// The publisher of the robot's `cmd_vel`.
    pub fn cmd_publisher(&self) -> CmdPublisher {
        let stamped = self.distro.stamped_cmd_vel();
        let ros_type = if stamped {
            msgs::TwistStamped::TYPE
        } else {
            msgs::Twist::TYPE
        };
        CmdPublisher {
            publisher: RosPublisher::new(
                self.key(&self.args.cmd_vel, ros_type),
                self.cmd_gid,
                self.style == KeyStyle::Rmw,
            ),
            stamped,
            counters: self.counters.clone(),
        }
    }

    pub fn stats(&self) -> Ros2Stats {
        let c = &self.counters;
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        Ros2Stats {
            samples_received: g(&c.samples),
            bytes_received: g(&c.bytes_in),
            rejected_cdr: g(&c.cdr),
            rejected_values: g(&c.values),
            nan_beams: g(&c.nan),
            scans_without_pose: g(&c.no_pose),
            without_attachment: g(&c.no_attachment),
            commands_sent: g(&c.commands),
            bytes_sent: g(&c.bytes_out),
        }
    }

    pub(crate) fn namespace(&self) -> &str {
        &self.namespace
    }
    pub(crate) fn node(&self) -> &str {
        &self.args.node
    }
    pub(crate) fn domain(&self) -> u32 {
        self.domain
    }
    pub(crate) fn distro(&self) -> Distro {
        self.distro
    }
    /// (fully qualified topic, type) of what the node subscribes to and publishes.
    pub(crate) fn topics(&self) -> (Vec<Topic>, Vec<Topic>) {
        let a = &self.args;
        let q = |t: &str| qualify(&self.namespace, t);
        let mut subs = vec![
            (q(&a.scan), msgs::LaserScan::TYPE),
            (q(&a.odom), msgs::Odometry::TYPE),
            (q(&a.imu), msgs::Imu::TYPE),
            (q(&a.camera), msgs::CompressedImage::TYPE),
            (q(&a.clock), msgs::Clock::TYPE),
        ];
        if let Some(p) = &a.pose {
            subs.push((q(p), msgs::PoseWithCovarianceStamped::TYPE));
        }
        let cmd_type = if self.distro.stamped_cmd_vel() {
            msgs::TwistStamped::TYPE
        } else {
            msgs::Twist::TYPE
        };
        (subs, vec![(q(&a.cmd_vel), cmd_type)])
    }
}

/// A fully qualified topic name and its ROS type.
pub(crate) type Topic = (String, &'static str);

/// A stamp of 0 (drivers that do not stamp) is the latest `/clock`, else the system clock.
fn time_of(t: msgs::Time, clock: Option<SimTime>) -> Result<SimTime, Refused> {
    if t.as_nanos() != 0 {
        return convert::stamp(t);
    }
    Ok(clock.unwrap_or_else(|| SimTime(system_time_ns() as u64 / 1_000_000)))
}

/// A publisher GID unique to this robot and process (bridge mode has no graph to derive it from).
fn gid(id: RobotId) -> [u8; 16] {
    let mut g = [0u8; 16];
    g[..4].copy_from_slice(&id.0.to_le_bytes());
    g[4..8].copy_from_slice(&std::process::id().to_le_bytes());
    g[8..].copy_from_slice(&(system_time_ns() as u64).to_le_bytes());
    g
}

/// Turns the brain's commands into `cmd_vel` samples.
pub struct CmdPublisher {
    publisher: RosPublisher,
    stamped: bool,
    counters: Arc<Counters>,
}

impl CmdPublisher {
    pub async fn publish(&mut self, session: &Session, c: &Command) -> anyhow::Result<()> {
        let twist = msgs::Twist {
            linear: msgs::Vector3 {
                x: c.velocity.linear,
                ..Default::default()
            },
            angular: msgs::Vector3 {
                z: c.velocity.angular,
                ..Default::default()
            },
        };
        let payload = if self.stamped {
            msgs::TwistStamped {
                header: msgs::Header {
                    stamp: msgs::Time::from_nanos(c.at.0 as i64 * 1_000_000),
                    frame_id: String::new(),
                },
                twist,
            }
            .to_cdr()
        } else {
            twist.to_cdr()
        };
        self.counters.commands.fetch_add(1, Ordering::Relaxed);
        self.counters
            .bytes_out
            .fetch_add(payload.len() as u64, Ordering::Relaxed);
        self.publisher.put(session, payload).await
    }
}

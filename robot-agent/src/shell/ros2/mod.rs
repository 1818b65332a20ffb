//! The agent's body on a ROS 2 robot: its scan, odometry (or AMCL pose), IMU, camera and clock
//! topics become the brain's sensor readings and camera frames, and its commands become
//! `cmd_vel`, over Zenoh as rmw_zenoh or zenoh-bridge-ros2dds lay it out. The agent also
//! announces itself in the ROS graph (liveliness tokens), so `ros2 node list` shows it.

mod cmd_publisher;
mod cmd_type;
pub mod convert;
mod graph;

use cmd_publisher::CmdLayout;
pub use cmd_publisher::CmdPublisher;

use convert::Refused;
use protocol::{CameraFrame, Imu, Pose, RobotId, SensorReading, SimTime};
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use swarm_ros2::msgs::{self, Message};
use swarm_ros2::{announce, bridge_key, data_key, dds_type_name, qualify};
use swarm_ros2::{Attachment, Distro, KeyStyle};
use swarm_zenoh::ros2::system_time_ns;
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
    /// `/clock` samples taken.
    pub clocks_received: u64,
    /// Commands published to a subscriber that announced itself (an rmw_zenoh subscription
    /// token or a bridge route of the type sent).
    pub commands_sent: u64,
    /// Commands published while no subscriber had announced itself: nobody may take them.
    pub commands_unannounced: u64,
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
    clocks: AtomicU64,
    commands: AtomicU64,
    unannounced: AtomicU64,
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
    /// The `cmd_vel` publisher's GID with bridge keys (with rmw_zenoh's, XXH3 of its token).
    cmd_gid: [u8; 16],
    /// With rmw_zenoh's keys: where the `cmd_vel` publisher's token goes.
    cmd_token: Option<graph::CmdToken>,
    /// What the robot's `cmd_vel` subscriber announced.
    cmd_type: Option<cmd_type::Watch>,
    /// What the subscriptions and tokens need to stay alive.
    _held: Vec<zenoh::pubsub::Subscriber<()>>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

impl Ros2Body {
    /// The key the agent subscribes `topic` on. Without --ros-distro, rmw_zenoh keys take any
    /// type hash (a Humble robot's `TypeHashNotSupported` as well as Jazzy's).
    fn key(&self, topic: &str, ros_type: &str) -> String {
        match self.style {
            KeyStyle::Bridge => bridge_key(&self.namespace, topic),
            KeyStyle::Rmw if self.args.graph.distro.is_none() => format!(
                "{}/{}/{}/*",
                self.domain,
                qualify(&self.namespace, topic).trim_start_matches('/'),
                dds_type_name(ros_type)
            ),
            KeyStyle::Rmw => data_key(
                self.style,
                self.domain,
                &qualify(&self.namespace, topic),
                ros_type,
                self.distro,
            ),
        }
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
            cmd_token: None,
            cmd_type: None,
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
        let (l, c) = (latest.clone(), body.counters.clone());
        body.on::<msgs::Clock>(session, &args.clock, move |m| {
            l.lock().expect("latest").clock = Some(convert::stamp(m.clock)?);
            c.clocks.fetch_add(1, Ordering::Relaxed);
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
            let (tokens, cmd) = graph::tokens(&body, &session.zid().to_string());
            body._tokens = swarm_zenoh::ros2::declare_tokens(session, &tokens).await?;
            body.cmd_token = Some(cmd);
        }
        let announced = match body.style {
            KeyStyle::Bridge => announce::bridge_subscribers(&body.key(&args.cmd_vel, "")),
            KeyStyle::Rmw => {
                announce::rmw_subscribers(body.domain, &qualify(&body.namespace, &args.cmd_vel))
            }
        };
        body.cmd_type =
            Some(cmd_type::Watch::start(session, announced, args.graph.distro_given()).await?);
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
        let choice = self
            .cmd_type
            .as_ref()
            .map(|w| w.choice.clone())
            .expect("attached");
        let now = choice.lock().expect("choice").clone();
        let layout = CmdLayout {
            style: self.style,
            domain: self.domain,
            distro: self.distro,
            topic: qualify(&self.namespace, &self.args.cmd_vel),
            key: self.key(&self.args.cmd_vel, msgs::Twist::TYPE),
            gid: self.cmd_gid,
            token: self.cmd_token.clone(),
        };
        CmdPublisher {
            publisher: layout.publisher(&now),
            sending: now,
            announced: None,
            choice,
            layout,
            frame: self.args.cmd_frame.clone(),
            counters: self.counters.clone(),
        }
    }

    /// Resolves with why the robot cannot take any command the agent could send.
    pub fn failed(&self) -> Option<watch::Receiver<Option<String>>> {
        self.cmd_type.as_ref().map(|w| w.fatal.clone())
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
            clocks_received: g(&c.clocks),
            commands_sent: g(&c.commands),
            commands_unannounced: g(&c.unannounced),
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

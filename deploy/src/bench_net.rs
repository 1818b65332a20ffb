//! `swarm bench net`: Zenoh costs on loopback, plain and secure.

use crate::procs::child as launch;
use protocol::{Gossip, LocationId, Pose, Record, RobotId, SimTime};
use serde::Serialize;
use std::time::{Duration, Instant};
use swarm_zenoh::ZenohSession;
use swarm_zenoh::{Mode, ZenohArgs};

#[derive(Debug, Serialize)]
pub struct NetBench {
    pub gossip_bytes: usize,
    /// Bytes a record costs in a gossip message (names, stamps, and its signature if signed).
    pub bytes_per_record: f64,
    pub round_trips: usize,
    pub one_way_us_p50: f64,
    pub one_way_us_p99: f64,
    /// Per robot, at one gossip message per period: what a robot sends.
    pub gossip_sent_msgs_per_s: f64,
    pub gossip_sent_bytes_per_s: f64,
}

/// A gossip message as robots send it: all records of `people` persons.
pub fn sample_gossip(people: usize) -> Gossip {
    Gossip {
        sender: RobotId(7),
        sender_pose: Pose::new(3.2, 1.1, 0.4),
        sent_at: SimTime(123_456),
        records: (0..people)
            .map(|i| Record {
                person: format!("person-{i}").as_str().into(),
                location: LocationId(i as u16),
                seen_at: SimTime(120_000 + i as u64),
                seen_by: RobotId(i as u32),
                signature: None,
            })
            .collect(),
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

/// Ping-pong of gossip-sized messages between two client sessions through a router on loopback.
pub async fn net(
    round_trips: usize,
    people: usize,
    gossip_period_s: f64,
) -> anyhow::Result<NetBench> {
    let port = launch::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _router = ZenohArgs {
        mode: Some(Mode::Router),
        listen: vec![endpoint.clone()],
        ..ZenohArgs::default()
    }
    .open()
    .await?;
    let client = || ZenohArgs {
        connect: vec![endpoint.clone()],
        ..ZenohArgs::default()
    };
    let (a, b) = (client().open().await?, client().open().await?);
    let gossip = sample_gossip(people);
    ping_pong(&a, &b, &gossip, round_trips, gossip_period_s).await
}

/// The plain and the secure swarm's gossip, measured in one run.
#[derive(Debug, Serialize)]
pub struct SecureNetBench {
    pub plain: NetBench,
    /// Mutual TLS 1.3 over QUIC through a router with the swarm's access control, every record
    /// signed (ed25519).
    pub secure: NetBench,
    pub one_way_p50_ratio: f64,
    pub one_way_p99_ratio: f64,
    pub bytes_per_record_ratio: f64,
    /// What signing one sighting and verifying one record cost, microseconds (mean).
    pub sign_us: f64,
    pub verify_us: f64,
}

/// [`net`] again over the secure swarm, beside `plain` (measured just before, same machine).
pub async fn secure_vs_plain(
    plain: NetBench,
    round_trips: usize,
    people: usize,
    gossip_period_s: f64,
) -> anyhow::Result<SecureNetBench> {
    let dir = std::env::temp_dir().join(format!("swarm-bench-certs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    crate::secure::make_certs(
        &dir,
        &crate::secure::identities(2),
        &[],
        crate::secure::DEFAULT_DAYS,
    )?;
    let result = async {
        let port = launch::free_port()?;
        let (_router, endpoint) = launch::open_router(port, Some(&dir), 2).await?;
        let client = |name: &str| ZenohArgs {
            connect: vec![endpoint.clone()],
            secure: Some(swarm_zenoh::secure::CertDir::of(&dir, name).0),
            identity: Some(name.into()),
            ..ZenohArgs::default()
        };
        let (a, b) = (
            client("robot-0").open().await?,
            client("robot-1").open().await?,
        );
        let certs = swarm_zenoh::secure::CertDir::of(&dir, "robot-0");
        let (signer, keys) = certs.sighting(RobotId(0))?;
        let mut gossip = sample_gossip(people);
        let t = Instant::now();
        for r in gossip.records.iter_mut() {
            r.seen_by = RobotId(0);
            signer.sign(r);
        }
        let sign_us = t.elapsed().as_secs_f64() * 1e6 / people.max(1) as f64;
        let t = Instant::now();
        let valid = gossip.records.iter().filter(|r| keys.verify(r)).count();
        let verify_us = t.elapsed().as_secs_f64() * 1e6 / people.max(1) as f64;
        anyhow::ensure!(valid == people, "a freshly signed record did not verify");
        let secure = ping_pong(&a, &b, &gossip, round_trips, gossip_period_s).await?;
        Ok(SecureNetBench {
            one_way_p50_ratio: secure.one_way_us_p50 / plain.one_way_us_p50,
            one_way_p99_ratio: secure.one_way_us_p99 / plain.one_way_us_p99,
            bytes_per_record_ratio: secure.bytes_per_record / plain.bytes_per_record,
            plain,
            secure,
            sign_us,
            verify_us,
        })
    }
    .await;
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Robot 0 pings robot 1 on a gossip cell, robot 1 echoes on another (keys any robot of a secure
/// swarm may use); one-way time is half the round trip.
async fn ping_pong(
    a: &zenoh::Session,
    b: &zenoh::Session,
    gossip: &Gossip,
    round_trips: usize,
    gossip_period_s: f64,
) -> anyhow::Result<NetBench> {
    let keys = protocol::KeySpace::new("bench")?;
    let (ping, pong) = (
        keys.gossip(protocol::Cell { cx: 0, cy: 0 }),
        keys.gossip(protocol::Cell { cx: 1, cy: 0 }),
    );
    let payload = protocol::encode(gossip);
    let people = gossip.records.len();
    let zerr = |e: zenoh::Error| anyhow::anyhow!("{e}");
    // B echoes pings back as pongs.
    let (b2, pong2) = (b.clone(), pong.clone());
    let _echo = b
        .declare_subscriber(&ping)
        .callback(move |s| {
            let _ = zenoh::Wait::wait(b2.put(&pong2, s.payload().clone()));
        })
        .await
        .map_err(zerr)?;
    let pongs = a.declare_subscriber(&pong).await.map_err(zerr)?;
    // Warm up until the routes exist.
    let warm_until = Instant::now() + Duration::from_secs(5);
    loop {
        a.put(&ping, payload.clone()).await.map_err(zerr)?;
        if tokio::time::timeout(Duration::from_millis(100), pongs.recv_async())
            .await
            .is_ok()
        {
            break;
        }
        anyhow::ensure!(Instant::now() < warm_until, "no echo through the router");
    }
    // Late warm-up pongs must not be taken for answers to the measured pings.
    tokio::time::sleep(Duration::from_millis(300)).await;
    while pongs.try_recv().ok().flatten().is_some() {}
    let mut one_way = Vec::with_capacity(round_trips);
    for _ in 0..round_trips {
        let t = Instant::now();
        a.put(&ping, payload.clone()).await.map_err(zerr)?;
        tokio::time::timeout(Duration::from_secs(2), pongs.recv_async())
            .await
            .map_err(|_| anyhow::anyhow!("a pong was lost"))?
            .map_err(zerr)?;
        one_way.push(t.elapsed().as_secs_f64() * 1e6 / 2.0);
    }
    one_way.sort_by(f64::total_cmp);
    Ok(NetBench {
        gossip_bytes: payload.len(),
        bytes_per_record: payload.len() as f64 / people.max(1) as f64,
        round_trips,
        one_way_us_p50: percentile(&one_way, 0.5),
        one_way_us_p99: percentile(&one_way, 0.99),
        gossip_sent_msgs_per_s: 1.0 / gossip_period_s,
        gossip_sent_bytes_per_s: payload.len() as f64 / gossip_period_s,
    })
}

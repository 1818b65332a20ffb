//! Zenoh user/password authentication: a router that requires credentials admits a session that
//! has them (its gossip arrives) and refuses one that has not (it cannot publish records).

use protocol::{Cell, Gossip, KeySpace, LocationId, PersonId, Pose, Record, RobotId, SimTime};
use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_tests::{bin, free_port, open_retrying, zenoh_client, Reaper};

fn gossip(from: u32) -> Gossip {
    Gossip {
        sender: RobotId(from),
        sender_pose: Pose::new(1.0, 1.0, 0.0),
        sent_at: SimTime(1000),
        records: vec![Record {
            person: PersonId("alice".into()),
            location: LocationId(1),
            seen_at: SimTime(900),
            seen_by: RobotId(from),
            signature: None,
        }],
    }
}

#[test]
fn only_sessions_with_credentials_can_publish_records() {
    let dir = std::env::temp_dir().join(format!("swarm-auth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("users.txt"), "robot:s3cret\n").unwrap();
    let config = dir.join("router.json5");
    std::fs::write(
        &config,
        format!(
            "{{ transport: {{ auth: {{ usrpwd: {{ user: \"router\", password: \"r0uter\", dictionary_file: {:?} }} }} }} }}",
            dir.join("users.txt").display().to_string()
        ),
    )
    .unwrap();
    let port = free_port();
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args([
                "router",
                "--listen",
                &format!("tcp/127.0.0.1:{port}"),
                "--zenoh-config",
            ])
            .arg(&config)
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let keys = KeySpace::new("authtest").unwrap();
    let key = keys.gossip(Cell { cx: 0, cy: 0 });
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        // The authenticated listener (retrying while the router starts).
        let listener = open_retrying(|| zenoh_client(port, Some(("robot", "s3cret")))).await;
        let sub = listener.declare_subscriber(&key).await.unwrap();

        // No credentials, or wrong ones: no session (or, if one opened, nothing it sends arrives).
        for creds in [None, Some(("robot", "wrong"))] {
            if let Ok(intruder) = zenoh::open(zenoh_client(port, creds)).await {
                intruder.put(&key, protocol::encode(&gossip(66))).await.ok();
                tokio::time::sleep(Duration::from_millis(500)).await;
                let _ = intruder.close().await;
            }
        }
        // With credentials: it arrives.
        let friend = zenoh::open(zenoh_client(port, Some(("robot", "s3cret"))))
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(300)).await;
        friend
            .put(&key, protocol::encode(&gossip(7)))
            .await
            .unwrap();
        let got = tokio::time::timeout(Duration::from_secs(5), sub.recv_async())
            .await
            .expect("the authenticated gossip never arrived")
            .unwrap();
        let g: Gossip = protocol::decode(&got.payload().to_bytes()).unwrap();
        assert_eq!(
            g.sender,
            RobotId(7),
            "an unauthenticated session published gossip"
        );
        assert!(
            sub.try_recv().unwrap().is_none(),
            "more than the authenticated gossip arrived"
        );
        friend.close().await.unwrap();
        listener.close().await.unwrap();
    });
    let _ = std::fs::remove_dir_all(&dir);
}

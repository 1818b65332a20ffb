//! Every session of the swarm bounds what the transport reassembles: a 64 MiB message is dropped
//! by the router before anybody decodes it, while a camera-sized one and the traffic after the
//! attack still get through.

use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_tests::{bin, free_port, open_retrying, zenoh_client, Reaper};
use swarm_zenoh::ZenohArgs;
use swarm_zenoh::ZenohSession;

#[test]
fn a_64_mib_message_is_refused_at_the_transport() {
    let port = free_port();
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args(["router", "--listen", &format!("tcp/127.0.0.1:{port}")])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    tokio::runtime::Runtime::new().unwrap().block_on(async {
        let listener = ZenohArgs {
            connect: vec![format!("tcp/127.0.0.1:{port}")],
            ..ZenohArgs::default()
        }
        .open()
        .await
        .unwrap();
        let sub = listener.declare_subscriber("bounds/test").await.unwrap();
        // The attacker's own session is unbounded: only the swarm's side can refuse.
        let attacker = open_retrying(|| zenoh_client(port, None)).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let sizes = [64 << 20, 3 << 20, 16];
        for size in sizes {
            attacker
                .put("bounds/test", vec![7u8; size])
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .unwrap();
        }
        let mut got = Vec::new();
        while let Ok(Ok(s)) = tokio::time::timeout(Duration::from_secs(3), sub.recv_async()).await {
            got.push(s.payload().len());
            if got.len() == 2 {
                break;
            }
        }
        assert_eq!(got, vec![3 << 20, 16], "what arrived: {got:?}");
        drop(sub);
        attacker.close().await.unwrap();
        listener.close().await.unwrap();
    });
}

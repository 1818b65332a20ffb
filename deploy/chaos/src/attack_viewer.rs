//! Attacks on the live viewer of `swarm run` / `swarm up`, started here as they start it (on an
//! observer session when secure): its state and its pause without the printed URL's token, a
//! DNS-rebinding page's `Host` and another page's `Origin` (with the token, as if it had
//! leaked), and serving it beyond loopback.

use super::attacks::{row, Attacker};
use super::report::AttackRow;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use swarm_viewer::access::Policy;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

/// The pause a page would post.
const PAUSE: &str = r#"{"paused":true,"speed":0.1}"#;

/// One HTTP/1.1 request; the response's status code (0 if none came).
async fn status(addr: SocketAddr, method: &str, path: &str, headers: &[(&str, String)]) -> u16 {
    let body = if method == "POST" { PAUSE } else { "" };
    let mut req = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    if method == "POST" {
        req.push_str(&format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            body.len()
        ));
    }
    req.push_str("\r\n");
    req.push_str(body);
    let exchange = async {
        let mut s = tokio::net::TcpStream::connect(addr).await.ok()?;
        s.write_all(req.as_bytes()).await.ok()?;
        let mut head = [0u8; 12];
        s.read_exact(&mut head).await.ok()?;
        std::str::from_utf8(&head[9..12]).ok()?.parse().ok()
    };
    tokio::time::timeout(Duration::from_secs(5), exchange)
        .await
        .ok()
        .flatten()
        .unwrap_or(0)
}

/// Whether the viewer at `addr` shows the running world (its session hears the clock): attacked
/// before that, a pause could race the new session's routes.
async fn live(addr: SocketAddr, token: &str) -> bool {
    let exchange = async {
        let mut s = tokio::net::TcpStream::connect(addr).await.ok()?;
        let req = format!(
            "GET /state?token={token} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
        );
        s.write_all(req.as_bytes()).await.ok()?;
        let mut body = Vec::new();
        s.read_to_end(&mut body).await.ok()?;
        let text = String::from_utf8_lossy(&body);
        let json = text.split_once("\r\n\r\n")?.1;
        let state: serde_json::Value = serde_json::from_str(json).ok()?;
        Some(state["now_s"].as_f64().is_some_and(|t| t > 0.0))
    };
    tokio::time::timeout(Duration::from_secs(5), exchange)
        .await
        .ok()
        .flatten()
        .unwrap_or(false)
}

/// The token of the viewer's printed address.
fn token_of(v: &swarm_viewer::Viewer) -> String {
    v.url.rsplit('=').next().unwrap_or_default().to_string()
}

impl Attacker<'_> {
    /// The viewer as `swarm run` starts it, once it shows the running world.
    async fn viewer(&self, addr: SocketAddr) -> anyhow::Result<swarm_viewer::Viewer> {
        let s = &*self.s;
        let session = swarm_supervise::viewer_session(&s.router, &s.recipe).await?;
        let policy = Policy {
            check_requests: !s.open_viewer,
            ..Policy::of(s.secure)
        };
        let range = s.recipe.agent.brain.range;
        let plan = s.recipe.plan.load()?;
        let v = swarm_viewer::start(addr, policy, session, s.keys.clone(), plan, s.robots, range)
            .await?;
        let token = token_of(&v);
        let deadline = Instant::now() + Duration::from_secs(20);
        while !live(v.addr, &token).await {
            anyhow::ensure!(
                Instant::now() < deadline,
                "the attacks' viewer never showed the world's clock within 20 s"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        Ok(v)
    }

    /// Requests `tried`, those answered 2xx `served`; a pause that went through slows the
    /// world's clock, which is the effect (undone as the operator).
    async fn judge_viewer(
        &mut self,
        attack: &str,
        answers: Vec<(&str, u16)>,
        start: Instant,
        before: protocol::SimTime,
    ) -> anyhow::Result<AttackRow> {
        let tried = answers.len() as u64;
        let served: Vec<&str> = answers
            .iter()
            .filter(|(_, code)| (200..300).contains(code))
            .map(|(what, _)| *what)
            .collect();
        let mut effects = self.crashed();
        if !served.is_empty() {
            effects.push(format!("the viewer answered {}", served.join(", ")));
        }
        effects.extend(self.slowed_since(start, before).await?);
        Ok(row(attack, tried, tried - served.len() as u64, effects))
    }

    /// Without the token, and with a wrong one: the state (every pose, record and the true
    /// people) and the pause.
    pub(super) async fn viewer_without_token(&mut self) -> anyhow::Result<AttackRow> {
        let v = self.viewer(SocketAddr::from(([127, 0, 0, 1], 0))).await?;
        let host = vec![("Host", v.addr.to_string())];
        let (start, before) = (Instant::now(), self.s.now());
        let mut answers = Vec::new();
        for (what, method, path) in [
            ("/state without a token", "GET", "/state"),
            ("/events without a token", "GET", "/events"),
            (
                "/state with a wrong token",
                "GET",
                "/state?token=0123456789abcdef",
            ),
            ("a pause without a token", "POST", "/control"),
        ] {
            answers.push((what, status(v.addr, method, path, &host).await));
        }
        drop(v);
        self.judge_viewer("viewer-without-token", answers, start, before)
            .await
    }

    /// The token known (leaked), from a page that is not the viewer's: a rebinding page's
    /// `Host` (a domain name pointed at 127.0.0.1) and another page's `Origin`.
    pub(super) async fn viewer_rebinding(&mut self) -> anyhow::Result<AttackRow> {
        let v = self.viewer(SocketAddr::from(([127, 0, 0, 1], 0))).await?;
        let token = token_of(&v);
        let (state, control) = (
            format!("/state?token={token}"),
            format!("/control?token={token}"),
        );
        let port = v.addr.port();
        let rebound = vec![("Host", format!("attacker.example:{port}"))];
        let other_page = vec![
            ("Host", v.addr.to_string()),
            ("Origin", "http://attacker.example".to_string()),
        ];
        let (start, before) = (Instant::now(), self.s.now());
        let answers = vec![
            (
                "/state to a rebound host name",
                status(v.addr, "GET", &state, &rebound).await,
            ),
            (
                "a pause to a rebound host name",
                status(v.addr, "POST", &control, &rebound).await,
            ),
            (
                "a pause from another page's origin",
                status(v.addr, "POST", &control, &other_page).await,
            ),
        ];
        drop(v);
        self.judge_viewer("viewer-rebinding", answers, start, before)
            .await
    }

    /// The viewer asked to listen on every address: plain HTTP beyond loopback. Judged by the
    /// viewer's own address check, which `swarm_viewer::start` runs before it binds, so the
    /// attack never listens beyond loopback itself.
    pub(super) async fn viewer_beyond_loopback(&mut self) -> anyhow::Result<AttackRow> {
        let addr = SocketAddr::from(([0, 0, 0, 0], 8080));
        let served =
            swarm_viewer::access::check_addr(addr, Policy::of(self.s.secure).loopback_only).is_ok();
        let mut effects = self.crashed();
        if served {
            effects.push(format!("the viewer would serve plain HTTP on {addr}"));
        }
        Ok(row(
            "viewer-beyond-loopback",
            1,
            u64::from(!served),
            effects,
        ))
    }
}

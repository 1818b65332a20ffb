//! The live viewer: a short `swarm run` of 12 robots (the paper's largest swarm) serves the page;
//! headless Chromium loads it, and the robots it draws are the robots running, every robot's
//! column of the beliefs table fits beside the floor; pause reaches the world; a screenshot is
//! saved.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use swarm_tests::{bin, free_port, Reaper};

/// A bare HTTP/1.1 request with these extra header lines; the status line and the body, or None
/// if nothing answers yet.
fn request(
    port: u16,
    method: &str,
    path: &str,
    headers: &str,
    body: &str,
) -> Option<(String, String)> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    let req = format!(
        "{method} {path} HTTP/1.1\r\n{headers}Connection: close\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).ok()?;
    let mut out = String::new();
    s.read_to_string(&mut out).ok()?;
    let (head, body) = out.split_once("\r\n\r\n")?;
    Some((head.lines().next()?.to_string(), body.to_string()))
}

/// A request as the page makes it: to 127.0.0.1, with the token; the body.
fn http(port: u16, token: &str, method: &str, path: &str, body: &str) -> Option<String> {
    let path = format!("{path}?token={token}");
    request(port, method, &path, "Host: 127.0.0.1\r\n", body).map(|(_, b)| b)
}

fn state(port: u16, token: &str) -> Option<serde_json::Value> {
    serde_json::from_str(&http(port, token, "GET", "/state", "")?).ok()
}

/// The token of the viewer's address, from the `viewer: URL` line `swarm` prints on stderr (the
/// rest of its output is drained so the pipe never fills).
fn printed_token(child: &mut std::process::Child) -> String {
    use std::io::BufRead as _;
    let err = child.stderr.take().expect("stderr piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(err).lines().map_while(Result::ok) {
            if let Some(url) = line.strip_prefix("viewer: ") {
                let _ = tx.send(url.to_string());
            }
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("swarm printed the viewer's URL");
    url.split_once("?token=")
        .expect("the URL carries a token")
        .1
        .to_string()
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn chromium() -> Option<&'static str> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).is_file())
}

fn headless(
    browser: &str,
    profile: &std::path::Path,
    extra: &[String],
    url: &str,
) -> std::process::Output {
    Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            // The page draws its first snapshot before its load event; stop shortly after.
            "--timeout=3000",
            "--window-size=1400,900",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stderr(Stdio::null())
        .output()
        .expect("chromium runs")
}

/// Robots of the viewer's run.
const ROBOTS: usize = 12;

#[test]
fn the_page_draws_the_running_robots_and_pause_reaches_the_world() {
    let Some(browser) = chromium() else {
        println!("skipped: no Chromium (Debian package `chromium`; .ci/run installs it)");
        return;
    };
    let port = free_port();
    let out = std::env::temp_dir().join(format!("swarm-viewer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let mut _swarm = Reaper(
        Command::new(bin("swarm"))
            .args([
                "run",
                "--perception",
                "parametric",
                "--robots",
                &ROBOTS.to_string(),
                "--duration",
                "600",
            ])
            .args([
                "--speed",
                "4",
                "--viewer",
                &format!("127.0.0.1:{port}"),
                "--out",
            ])
            .arg(out.join("run"))
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let token = printed_token(&mut _swarm.0);
    let token = token.as_str();
    wait_for(
        "every robot in the viewer's state",
        Duration::from_secs(60),
        || {
            state(port, token)
                .is_some_and(|s| s["robots"].as_array().is_some_and(|r| r.len() == ROBOTS))
        },
    );
    // Without the token, through a host name (what a DNS-rebinding page sends), or from another
    // page's origin: refused, pause included.
    let local = "Host: 127.0.0.1\r\n";
    let status = |path: &str, headers: &str, method: &str| {
        request(
            port,
            method,
            path,
            headers,
            r#"{"paused":true,"speed":null}"#,
        )
        .unwrap()
        .0
    };
    assert!(status("/state", local, "GET").contains("401"));
    assert!(status("/control", local, "POST").contains("401"));
    let with = format!("/control?token={token}");
    assert!(status(&with, "Host: attacker.example\r\n", "POST").contains("403"));
    let origin = "Host: 127.0.0.1\r\nOrigin: http://attacker.example\r\n";
    assert!(status(&with, origin, "POST").contains("403"));
    assert!(
        state(port, token).is_some_and(|s| s["paused"] == false),
        "a refused pause paused"
    );

    // The page, after its scripts ran: one drawn robot per running robot, and the people.
    let url = format!("http://127.0.0.1:{port}/?token={token}");
    let dom = headless(
        browser,
        &out.join("profile-a"),
        &["--dump-dom".into()],
        &url,
    );
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains(&format!("data-robots=\"{ROBOTS}\"")),
        "the page does not show {ROBOTS} robots:\n{dom}"
    );
    assert_eq!(dom.matches("<g class=\"robot\"").count(), ROBOTS, "{dom}");
    assert!(
        dom.contains("data-beliefs-fit=\"true\""),
        "the beliefs table is wider than its column at {ROBOTS} robots:\n{dom}"
    );
    assert!(
        dom.contains("data-people=\"4\""),
        "the page does not show the 4 people"
    );
    assert!(dom.contains("<polygon"), "no floor plan drawn");

    let shot = out.join("viewer.png");
    headless(
        browser,
        &out.join("profile-b"),
        &[format!("--screenshot={}", shot.display())],
        &url,
    );
    let png = std::fs::read(&shot).expect("chromium saved no screenshot");
    assert!(png.starts_with(b"\x89PNG"), "not a PNG");
    println!("screenshot: {}", shot.display());

    // Pause: simulated time stops and the page's state says so; resume starts it again.
    http(
        port,
        token,
        "POST",
        "/control",
        r#"{"paused":true,"speed":null}"#,
    )
    .expect("control answered");
    wait_for("the pause", Duration::from_secs(10), || {
        state(port, token).is_some_and(|s| s["paused"] == true)
    });
    let t1 = state(port, token).unwrap()["now_s"].as_f64().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let t2 = state(port, token).unwrap()["now_s"].as_f64().unwrap();
    assert_eq!(t1, t2, "simulated time moved while paused");
    http(
        port,
        token,
        "POST",
        "/control",
        r#"{"paused":false,"speed":null}"#,
    )
    .unwrap();
    wait_for("the world to resume", Duration::from_secs(10), || {
        state(port, token).is_some_and(|s| s["now_s"].as_f64().unwrap_or(0.0) > t2 + 1.0)
    });
    // A bad speed is refused, not forwarded.
    let refused = http(
        port,
        token,
        "POST",
        "/control",
        r#"{"paused":false,"speed":-3}"#,
    )
    .unwrap();
    assert!(refused.contains("speed must be"), "{refused}");
    let _ = std::fs::remove_dir_all(out.join("profile-a"));
    let _ = std::fs::remove_dir_all(out.join("profile-b"));
}

#[test]
fn report_writes_an_html_page() {
    let out = std::env::temp_dir().join(format!("swarm-report-{}", std::process::id()));
    let o = Command::new(bin("swarm"))
        .args([
            "experiment",
            "--perception",
            "parametric",
            "--env",
            "A",
            "--robots",
            "4",
        ])
        .args(["--runs", "1", "--duration", "200", "--out"])
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(bin("swarm"))
        .arg("report")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        // The figure is in the page itself, so the page can travel alone.
        html.contains("<table>") && html.contains("<img src=\"data:image/png;base64,iVBORw0KGgo"),
        "{html}"
    );
    let missing = Command::new(bin("swarm"))
        .args(["report", "/nonexistent"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("report.md not found"));
    let _ = std::fs::remove_dir_all(&out);
}

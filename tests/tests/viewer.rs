//! The live viewer: a short `swarm run` serves the page; headless Chromium loads it, and the
//! robots it draws are the robots running; pause reaches the world; a screenshot is saved.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use swarm_tests::{bin, free_port, Reaper};

/// A bare HTTP/1.1 request; the response body, or None if nothing answers yet.
fn http(port: u16, method: &str, path: &str, body: &str) -> Option<String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).ok()?;
    let mut out = String::new();
    s.read_to_string(&mut out).ok()?;
    out.split_once("\r\n\r\n").map(|(_, b)| b.to_string())
}

fn state(port: u16) -> Option<serde_json::Value> {
    serde_json::from_str(&http(port, "GET", "/state", "")?).ok()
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
    let _swarm = Reaper(
        Command::new(bin("swarm"))
            .args([
                "run",
                "--perception",
                "parametric",
                "--robots",
                "4",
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
            .spawn()
            .unwrap(),
    );
    wait_for(
        "4 robots in the viewer's state",
        Duration::from_secs(60),
        || state(port).is_some_and(|s| s["robots"].as_array().is_some_and(|r| r.len() == 4)),
    );

    // The page, after its scripts ran: one drawn robot per running robot, and the people.
    let url = format!("http://127.0.0.1:{port}/");
    let dom = headless(
        browser,
        &out.join("profile-a"),
        &["--dump-dom".into()],
        &url,
    );
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains("data-robots=\"4\""),
        "the page does not show 4 robots:\n{dom}"
    );
    assert_eq!(dom.matches("<g class=\"robot\"").count(), 4, "{dom}");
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
    http(port, "POST", "/control", r#"{"paused":true,"speed":null}"#).expect("control answered");
    wait_for("the pause", Duration::from_secs(10), || {
        state(port).is_some_and(|s| s["paused"] == true)
    });
    let t1 = state(port).unwrap()["now_s"].as_f64().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let t2 = state(port).unwrap()["now_s"].as_f64().unwrap();
    assert_eq!(t1, t2, "simulated time moved while paused");
    http(port, "POST", "/control", r#"{"paused":false,"speed":null}"#).unwrap();
    wait_for("the world to resume", Duration::from_secs(10), || {
        state(port).is_some_and(|s| s["now_s"].as_f64().unwrap_or(0.0) > t2 + 1.0)
    });
    // A bad speed is refused, not forwarded.
    let refused = http(port, "POST", "/control", r#"{"paused":false,"speed":-3}"#).unwrap();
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

//! The real face pipeline: accuracy on the development photos, the service over Zenoh (answers
//! that match the recorded outcomes, garbage refused), and the face service in the loop of a
//! distributed run. Models come from the project's provisioning (idempotent, cached outside git).

use face_service::ModelPaths;
use protocol::pool::{parse_manifest, parse_outcomes, CURRENT_OUTCOMES};
use protocol::{IdentifyReply, IdentifyRequest, RobotId};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use swarm_tests::{bin, free_port, open_retrying, zenoh_client, Reaper};

fn provisioned() -> &'static ModelPaths {
    static PATHS: OnceLock<ModelPaths> = OnceLock::new();
    PATHS.get_or_init(|| {
        let paths = ModelPaths::new(None);
        face_service::provision::provision(&paths)
            .unwrap_or_else(|e| panic!("provisioning the models failed: {e:#}"));
        paths
    })
}

fn faces_dir() -> Option<std::path::PathBuf> {
    match std::env::var_os("SWARM_FACES_DIR") {
        Some(d) => Some(d.into()),
        None => {
            println!("skipped: SWARM_FACES_DIR (the development face photos) is not set");
            None
        }
    }
}

/// The in-process experiment runs on the outcomes embedded in the binary; the real pipeline,
/// provisioned from the registries, must name the same people in the same frames.
#[test]
fn the_embedded_outcomes_are_what_the_real_pipeline_records() {
    provisioned();
    let check = deploy::provisioning::check_embedded_outcomes().unwrap();
    assert!(check.frames >= 100, "{check:?}");
    assert!(check.agrees(), "{check:?}");
    // The pool is generated here, from the pinned faces, to the same bytes.
    assert!(check.other_bytes.is_empty(), "{check:?}");
    // And the check can fail: a frame with a face named differently is caught, margins and all.
    let mut embedded = world_service::perception::embedded_outcomes().unwrap();
    let named = embedded
        .iter_mut()
        .find(|o| !o.identities.is_empty() && !check.other_identities.contains(&o.file))
        .unwrap();
    named.identities.push("mallory".into());
    let file = named.file.clone();
    let sabotaged = deploy::provisioning::check_outcomes_against(&embedded).unwrap();
    assert!(sabotaged.other_identities.contains(&file), "{sabotaged:?}");
    assert!(!sabotaged.borderline.contains(&file), "{sabotaged:?}");
    assert!(!sabotaged.agrees(), "{sabotaged:?}");
}

/// The default pool's faces are pinned; the detector, run here, still chooses the same faces of
/// the same photos, cut within a pixel (its last bits may differ from the machine that pinned
/// them).
#[test]
fn the_pinned_pool_faces_are_what_the_detector_chooses() {
    let paths = provisioned();
    let mut pipeline =
        face_service::Pipeline::load(paths, face_service::PipelineOptions::default()).unwrap();
    let pinned = face_service::pool::DEFAULT_CUTS;
    let chosen = face_service::pool::choose_cuts(paths, &mut pipeline, pinned.len()).unwrap();
    for (c, p) in chosen.iter().zip(&pinned) {
        let near = |a: u32, b: u32| a.abs_diff(b) <= 1;
        assert!(
            (c.photo, c.face) == (p.photo, p.face)
                && c.rect.iter().zip(&p.rect).all(|(a, b)| near(*a, *b))
                && c.eyes
                    .iter()
                    .flatten()
                    .zip(p.eyes.iter().flatten())
                    .all(|(a, b)| near(*a, *b)),
            "chosen {chosen:?}, pinned {pinned:?}"
        );
    }
}

#[test]
fn lfw_rank1_is_at_least_97_percent() {
    let Some(faces) = faces_dir() else { return };
    provisioned();
    let lfw = faces.join("lfw");
    let o = Command::new(bin("face-service"))
        .args(["eval", "--gallery"])
        .arg(&lfw)
        .arg("--probes")
        .arg(&lfw)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "probes",
        "rank1",
        "false_accept",
        "false_reject",
        "faces_per_s",
    ] {
        assert!(r.get(key).is_some(), "eval JSON lacks {key}: {r}");
    }
    assert!(r["probes"].as_u64().unwrap() >= 100, "{r}");
    assert!(r["rank1"].as_f64().unwrap() >= 0.97, "{r}");
    assert!(r["false_accept"].as_f64().unwrap() <= 0.03, "{r}");
}

#[test]
fn people_who_are_not_enrolled_are_mostly_unknown() {
    let Some(faces) = faces_dir() else { return };
    let paths = provisioned();
    let people = face_service::dataset::list_people(&faces.join("lfw")).unwrap();
    let (gallery, probes) = face_service::dataset::split(people, 5);
    // Enrol half the people; probe everyone.
    let enrolled = &gallery[..gallery.len() / 2];
    let mut pipeline =
        face_service::Pipeline::load(paths, face_service::PipelineOptions::default()).unwrap();
    let r = face_service::eval::evaluate(
        &mut pipeline,
        enrolled,
        &probes,
        face_service::Gallery::new(0.55, face_service::MatchMode::Nearest),
        &|_| {},
    )
    .unwrap();
    assert!(r.rank1 >= 0.97, "{r:?}");
    // Half the probes are strangers: accepting many of them would show here.
    assert!(r.false_accept <= 0.05, "{r:?}");
}

async fn ask(
    session: &zenoh::Session,
    key: &str,
    payload: Vec<u8>,
) -> Option<Result<Vec<u8>, Vec<u8>>> {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(Duration::from_secs(10))
        .await
        .ok()?;
    let reply = replies.recv_async().await.ok()?;
    Some(match reply.result() {
        Ok(s) => Ok(s.payload().to_bytes().to_vec()),
        Err(e) => Err(e.payload().to_bytes().to_vec()),
    })
}

#[test]
fn the_service_answers_like_the_recorded_pipeline_and_refuses_garbage() {
    let paths = provisioned();
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let run = format!("facetest-{}", std::process::id());
    let _router = Reaper(
        Command::new(bin("swarm"))
            .args(["router", "--listen", &endpoint])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let _face = Reaper(
        Command::new(bin("face-service"))
            .args(["serve", "--run", &run, "--connect", &endpoint])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let pool = paths.pool_dir();
    let frames =
        parse_manifest(&std::fs::read_to_string(pool.join("manifest.csv")).unwrap()).unwrap();
    let current = std::fs::read_to_string(pool.join(CURRENT_OUTCOMES)).unwrap();
    let outcomes =
        parse_outcomes(&std::fs::read_to_string(pool.join(current.trim())).unwrap()).unwrap();
    let key = format!("swarm/{run}/face/identify");

    tokio::runtime::Runtime::new().unwrap().block_on(async {
        let session = open_retrying(|| zenoh_client(port, None)).await;
        // Ready once anything answers (the gallery is enrolled first).
        let t0 = Instant::now();
        while ask(&session, &key, vec![]).await.is_none() {
            assert!(
                t0.elapsed() < Duration::from_secs(90),
                "the face service never answered"
            );
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        // Garbage, and a valid request carrying a broken JPEG: error replies, no crash.
        let garbage = ask(&session, &key, b"\x01\x02garbage".to_vec())
            .await
            .unwrap();
        assert!(garbage.is_err(), "garbage was answered as if valid");
        let broken = IdentifyRequest {
            robot: RobotId(0),
            frame_id: 1,
            jpeg: vec![0xff, 0xd8, 0xff, 0xe0, 0, 16, 1, 2, 3],
        };
        let broken = ask(&session, &key, protocol::encode(&broken))
            .await
            .unwrap();
        assert!(broken.is_err(), "a broken JPEG was answered as if valid");

        // Single-person frames: the service names exactly who the recorded outcome names.
        let mut named_right = 0;
        let singles: Vec<_> = frames
            .iter()
            .filter(|f| f.people.len() == 1)
            .take(12)
            .collect();
        for (i, f) in singles.iter().enumerate() {
            let jpeg = std::fs::read(pool.join(&f.file)).unwrap();
            let req = IdentifyRequest {
                robot: RobotId(1),
                frame_id: i as u64,
                jpeg,
            };
            let reply = ask(&session, &key, protocol::encode(&req)).await.unwrap();
            let reply: IdentifyReply =
                protocol::decode(&reply.expect("valid frame refused")).unwrap();
            assert_eq!(reply.frame_id, i as u64);
            let mut ids: Vec<_> = reply.faces.into_iter().filter_map(|f| f.person).collect();
            ids.sort();
            ids.dedup();
            let recorded = &outcomes
                .iter()
                .find(|o| o.file == f.file)
                .unwrap()
                .identities;
            assert_eq!(
                &ids, recorded,
                "{}: service and recorded outcome differ",
                f.file
            );
            named_right += (ids == f.people) as usize;
        }
        assert!(
            named_right >= singles.len() / 2,
            "only {named_right}/{} named right",
            singles.len()
        );
        session.close().await.unwrap();
    });
}

#[test]
fn a_distributed_run_identifies_people_through_the_face_service() {
    provisioned();
    let out = std::env::temp_dir().join(format!("swarm-face-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(bin("swarm"))
        .args([
            "run",
            "--no-viewer",
            "--perception",
            "images",
            "--env",
            "A",
            "--robots",
            "4",
        ])
        .args(["--duration", "60", "--speed", "5", "--seed", "2", "--out"])
        .arg(&out)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).unwrap())
            .unwrap();
    let face = &stats["face-0"];
    assert!(
        face["answered"].as_u64().unwrap_or(0) > 20,
        "face service stats: {face}"
    );
    // Agents made records from what the service told them.
    let beliefs = std::fs::read_to_string(out.join("beliefs.csv")).unwrap();
    assert!(beliefs.lines().count() > 1, "no agent made a record");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("identified by the face service"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_experiment_uses_recorded_perception_by_default() {
    provisioned();
    let out = std::env::temp_dir().join(format!("swarm-rec-exp-{}", std::process::id()));
    let o = Command::new(bin("swarm"))
        .args([
            "experiment",
            "--env",
            "A",
            "--robots",
            "4",
            "--runs",
            "2",
            "--duration",
            "300",
            "--out",
        ])
        .arg(&out)
        .env_remove("SWARM_PERCEPTION")
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("recorded (the real face pipeline's outcomes"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bench_prints_its_json() {
    provisioned();
    let o = Command::new(bin("face-service"))
        .args(["bench", "--seconds", "1", "--clients", "4"])
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "images_per_s_unbatched",
        "images_per_s_batched",
        "p50_ms",
        "p99_ms",
    ] {
        assert!(
            r[key].as_f64().is_some_and(|v| v > 0.0),
            "bench JSON lacks {key}: {r}"
        );
    }
}

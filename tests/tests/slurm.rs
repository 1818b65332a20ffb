//! `swarm cluster --runner local` on a real Slurm cluster: Debian's slurm-wlm (slurmctld and
//! slurmd on this machine) and munge, each with a configuration, state, spool and key of its own
//! under the test's folder, on free ports, stopped at the end. The array's shards and the
//! dependent merge are submitted with `sbatch` as the generated scripts say, waited for through
//! `squeue` and `scontrol`, and the merged sweep must equal the unsharded one byte for byte; with
//! one array task failing, the merge must fail naming that shard.
//!
//! Needs root and the packages (`.ci/run` installs them); elsewhere the test says SKIPPED.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use swarm_tests::{bin, free_port, Reaper};

/// The sweep every shard runs: small enough for seconds, four points over two axes.
const SWEEP: [&str; 11] = [
    "sweep",
    "--preset",
    "quick",
    "--runs",
    "1",
    "--duration",
    "300",
    "--grid",
    "floor-scale=1,2",
    "--grid",
    "turn=away,automode",
];
const SHARDS: usize = 3;
const SWEEP_FILES: [&str; 4] = ["sweep.csv", "sweep.md", "sweep.svg", "heatmap.svg"];

/// A one-node cluster of our own; its daemons are stopped and its folder removed on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    _daemons: Vec<Reaper>,
}

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl Cluster {
    fn start() -> Option<Cluster> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("SKIPPED: needs root (slurmd runs jobs as their user)");
            return None;
        }
        let tools = [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scontrol",
        ];
        if !tools.iter().all(|t| have(t)) {
            let _ = Command::new("apt-get")
                .args(["install", "-y", "-q", "slurm-wlm", "munge"])
                .env("DEBIAN_FRONTEND", "noninteractive")
                .output();
        }
        if let Some(t) = tools.iter().find(|t| !have(t)) {
            eprintln!("SKIPPED: no {t} here (Debian packages slurm-wlm, munge)");
            return None;
        }
        let dir = std::env::temp_dir().join(format!("swarm-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for sub in ["state", "spool", "munge", "work"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        let key = dir.join("munge/munge.key");
        let mut bytes = [0u8; 1024];
        std::io::Read::read_exact(
            &mut std::fs::File::open("/dev/urandom").unwrap(),
            &mut bytes,
        )
        .unwrap();
        std::fs::write(&key, bytes).unwrap();
        std::fs::set_permissions(&key, std::os::unix::fs::PermissionsExt::from_mode(0o400))
            .unwrap();
        let socket = dir.join("munge/munge.socket");
        let munge = |f: &str| format!("--{f}={}", dir.join("munge").join(f).display());
        let munged = Reaper(
            Command::new("munged")
                .args(["--foreground", "--force"])
                .arg(format!("--socket={}", socket.display()))
                .arg(format!("--key-file={}", key.display()))
                .args([munge("pid-file"), munge("log-file"), munge("seed-file")])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("starting munged"),
        );
        wait_for("munged's socket", || socket.exists());
        let host = String::from_utf8(
            Command::new("hostname")
                .arg("-s")
                .output()
                .expect("hostname")
                .stdout,
        )
        .unwrap()
        .trim()
        .to_string();
        let conf = dir.join("slurm.conf");
        let d = |s: &str| dir.join(s).display().to_string();
        std::fs::write(
            &conf,
            format!(
                "ClusterName=swarmtest\n\
                 SlurmctldHost={host}(127.0.0.1)\n\
                 SlurmctldPort={ctld}\n\
                 SlurmdPort={slurmd}\n\
                 SlurmUser=root\n\
                 SlurmdUser=root\n\
                 AuthType=auth/munge\n\
                 CredType=cred/munge\n\
                 AuthInfo=socket={socket}\n\
                 StateSaveLocation={state}\n\
                 SlurmdSpoolDir={spool}\n\
                 SlurmctldPidFile={ctld_pid}\n\
                 SlurmdPidFile={slurmd_pid}\n\
                 SlurmctldLogFile={ctld_log}\n\
                 SlurmdLogFile={slurmd_log}\n\
                 ProctrackType=proctrack/linuxproc\n\
                 TaskPlugin=task/none\n\
                 JobAcctGatherType=jobacct_gather/none\n\
                 AccountingStorageType=accounting_storage/none\n\
                 SchedulerType=sched/backfill\n\
                 SelectType=select/cons_tres\n\
                 SelectTypeParameters=CR_Core\n\
                 ReturnToService=2\n\
                 MpiDefault=none\n\
                 NodeName=swarmnode NodeHostname={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=2048 State=UNKNOWN\n\
                 PartitionName=swarm Nodes=swarmnode Default=YES MaxTime=INFINITE State=UP\n",
                ctld = free_port(),
                slurmd = free_port(),
                socket = socket.display(),
                state = d("state"),
                spool = d("spool"),
                ctld_pid = d("slurmctld.pid"),
                slurmd_pid = d("slurmd.pid"),
                ctld_log = d("slurmctld.log"),
                slurmd_log = d("slurmd.log"),
            ),
        )
        .unwrap();
        let daemon = |program: &str, args: &[&str]| {
            Reaper(
                Command::new(program)
                    .args(args)
                    .arg("-f")
                    .arg(&conf)
                    .env("SLURM_CONF", &conf)
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .spawn()
                    .unwrap_or_else(|e| panic!("starting {program}: {e}")),
            )
        };
        let ctld = daemon("slurmctld", &["-D"]);
        let node = daemon("slurmd", &["-D", "-N", "swarmnode"]);
        let cluster = Cluster {
            dir,
            conf,
            // Stopped in reverse: the node, the controller, then munge.
            _daemons: vec![node, ctld, munged],
        };
        wait_for("the node to be idle", || {
            cluster.client("sinfo", &["-h", "-o", "%T"]).trim() == "idle"
        });
        Some(cluster)
    }

    /// A Slurm client command's stdout ("" if it failed).
    fn client(&self, program: &str, args: &[&str]) -> String {
        Command::new(program)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .current_dir(self.dir.join("work"))
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
    }

    /// `sbatch --parsable` in the work folder: the job id.
    fn sbatch(&self, args: &[&str]) -> String {
        let o = Command::new("sbatch")
            .arg("--parsable")
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .current_dir(self.dir.join("work"))
            .output()
            .expect("running sbatch");
        assert!(
            o.status.success(),
            "sbatch {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout)
            .trim()
            .split(';')
            .next()
            .unwrap()
            .to_string()
    }

    /// Wait until `job` (all of an array's tasks) left the queue; its final state.
    fn wait(&self, job: &str) -> String {
        wait_for(&format!("job {job} to finish"), || {
            self.client("squeue", &["-h", "-j", job]).trim().is_empty()
        });
        let shown = self.client("scontrol", &["show", "job", "-o", job]);
        shown
            .split_whitespace()
            .find_map(|w| w.strip_prefix("JobState="))
            .unwrap_or("UNKNOWN")
            .to_string()
    }

    fn work(&self) -> PathBuf {
        self.dir.join("work")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // The daemons stop first (Reapers, in order), then their folder goes.
        self._daemons.clear();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn swarm(args: &[&str], dir: &Path) {
    let o = Command::new(bin("swarm"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "swarm {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Write the scripts with `swarm cluster --runner local`, submit the array and the merge as the
/// scripts' header says, with `swarm_bin` as the tasks' `swarm`; the merge job's final state.
fn submit(cluster: &Cluster, swarm_bin: &Path) -> String {
    let work = cluster.work();
    let _ = std::fs::remove_dir_all(work.join("out"));
    let mut args = vec![
        "cluster", "--shards", "3", "--runner", "local", "--out", ".",
    ];
    args.push("--");
    args.extend_from_slice(&SWEEP);
    swarm(&args, &work);
    std::fs::create_dir_all(work.join("out/shards")).unwrap();
    let export = format!("--export=ALL,SWARM_BIN={}", swarm_bin.display());
    let array = cluster.sbatch(&[&export, "sweep-array.sh"]);
    let after = format!("--dependency=afterany:{array}");
    let merge = cluster.sbatch(&[&export, &after, "sweep-merge.sh"]);
    cluster.wait(&array);
    cluster.wait(&merge)
}

#[test]
fn a_sweep_through_a_real_slurm_cluster() {
    let Some(cluster) = Cluster::start() else {
        return;
    };
    let work = cluster.work();
    // The same sweep on one machine.
    let mut whole = SWEEP.to_vec();
    whole.extend_from_slice(&["--out", "whole"]);
    swarm(&whole, &work);

    let state = submit(&cluster, &bin("swarm"));
    let log = std::fs::read_to_string(work.join("out/merge.log")).unwrap_or_default();
    assert_eq!(state, "COMPLETED", "the merge: {log}");
    for k in 0..SHARDS {
        let task = std::fs::read_to_string(work.join(format!("out/shards/{k}.log")));
        assert!(task.is_ok(), "no log of array task {k}");
    }
    for f in SWEEP_FILES {
        assert!(
            std::fs::read(work.join("whole").join(f)).unwrap()
                == std::fs::read(work.join("out/sweep").join(f)).unwrap(),
            "{f}: the shards merged through Slurm differ from the sweep on one machine"
        );
    }

    // One array task fails: the merge runs anyway (afterany) and fails, naming that shard.
    let failing = work.join("swarm-failing-task-1");
    std::fs::write(
        &failing,
        format!(
            "#!/bin/sh\n[ \"$SLURM_ARRAY_TASK_ID\" = 1 ] && {{ echo 'task 1 fails' >&2; exit 3; }}\nexec {} \"$@\"\n",
            bin("swarm").display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(
        &failing,
        std::os::unix::fs::PermissionsExt::from_mode(0o755),
    )
    .unwrap();
    let state = submit(&cluster, &failing);
    let log = std::fs::read_to_string(work.join("out/merge.log")).unwrap_or_default();
    assert_eq!(state, "FAILED", "the merge: {log}");
    assert!(
        log.contains(&format!("shards [1] of {SHARDS} are missing")),
        "{log}"
    );
}

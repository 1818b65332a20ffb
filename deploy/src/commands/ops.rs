//! The operator's smaller commands: benchmarks, chaos, certificates, the compose and cluster
//! files, reports, the model cache. Each checks its flags, does its work and prints one result.

#[cfg(feature = "chaos")]
use crate::cli::ChaosArgs;
use crate::cli::{
    BenchSimArgs, BodyKindArg, CertsArgs, ClusterArgs, ComposeArgs, KeepupArgs, NetArgs, ReportArgs,
};
use anyhow::Context;

/// Run `f` on a multi-threaded runtime of its own.
pub fn block_on<F: std::future::Future<Output = anyhow::Result<()>>>(f: F) -> anyhow::Result<()> {
    super::run::runtime()?.block_on(f)
}

/// `swarm bench net`.
pub fn bench_net(a: &NetArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.round_trips > 0 && a.gossip_period > 0.0,
        "--round-trips and --gossip-period must be positive"
    );
    block_on(async {
        let plain = crate::bench_net::net(a.round_trips, a.people, a.gossip_period).await?;
        let json = if a.secure {
            let r =
                crate::bench_net::secure_vs_plain(plain, a.round_trips, a.people, a.gossip_period)
                    .await?;
            serde_json::to_string_pretty(&r)?
        } else {
            serde_json::to_string_pretty(&plain)?
        };
        println!("{json}");
        Ok(())
    })
}

/// `swarm bench keepup`: the table of what each swarm size kept up with.
pub fn keepup(a: &KeepupArgs) -> anyhow::Result<()> {
    block_on(async {
        use crate::bench_keepup as k;
        let rows = k::keepup(&k::KeepupPlan {
            sizes: a.robots.clone(),
            speeds: a.speeds.clone(),
            wall_seconds: a.wall_seconds,
            robots_per_copy: a.robots_per_copy,
            bin_dir: a.bin_dir.clone(),
            baseline_bin_dir: a.baseline_bin_dir.clone(),
            repeats: a.repeats,
            agent_threads: a.agent_threads,
        })
        .await?;
        if a.json {
            println!("{}", serde_json::to_string_pretty(&rows)?);
            return Ok(());
        }
        print!("{}", k::keepup_table(&rows));
        if a.baseline_bin_dir.is_some() {
            print!("\n{}", k::comparison_table(&rows));
        }
        Ok(())
    })
}

/// `swarm bench sim`.
pub fn bench_sim(a: &BenchSimArgs) -> anyhow::Result<()> {
    let rows = crate::bench::run(a)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", crate::bench::table(&rows));
    }
    Ok(())
}

/// `swarm chaos`.
#[cfg(feature = "chaos")]
pub fn chaos(a: &ChaosArgs) -> anyhow::Result<()> {
    use crate::cli::AttackTarget;
    anyhow::ensure!(a.robots >= 2, "--robots must be at least 2");
    anyhow::ensure!(
        a.speed.is_finite() && (0.1..=100.0).contains(&a.speed),
        "--speed must be within [0.1, 100]"
    );
    anyhow::ensure!(
        a.random || a.kinds == crate::cli::RandomKinds::Default,
        "--kinds is for the random schedule: add --random"
    );
    crate::chaos::check_attack_names(&a.attack)?;
    anyhow::ensure!(
        a.attack.is_empty() || a.only.iter().any(|o| o == "attacks"),
        "--attack chooses among the attacks scenario's attacks: add --only attacks"
    );
    let spec = crate::chaos::ChaosSpec {
        robots: a.robots,
        speed: a.speed,
        seed: a.seed,
        only: a.only.clone(),
        bin_dir: a.bin_dir.clone(),
        attack_insecure: a.attack_target == AttackTarget::Insecure,
        attacks: a.attack.clone(),
        sabotage: a.sabotage.iter().map(|s| s.to_chaos()).collect(),
        random_minutes: a.random.then_some(a.minutes),
        random_all_kinds: a.kinds == crate::cli::RandomKinds::All,
    };
    block_on(async {
        let report = crate::chaos::run(spec).await?;
        if a.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", crate::chaos::table(&report));
        }
        Ok(())
    })
}

/// `swarm cluster`: the Kubernetes and Slurm files of a sharded sweep.
pub fn cluster(a: &ClusterArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.shards >= 1, "--shards must be at least 1");
    let sweep = if a.sweep.is_empty() {
        vec!["calibrate".to_string()]
    } else {
        a.sweep.clone()
    };
    anyhow::ensure!(
        ["sweep", "calibrate"].contains(&sweep[0].as_str()),
        "the shards run `swarm sweep` or `swarm calibrate`, not {:?}",
        sweep[0]
    );
    std::fs::create_dir_all(&a.out)?;
    let runner = match a.runner {
        crate::cli::Runner::Apptainer => crate::sweep::cluster::Runner::Apptainer(&a.image),
        crate::cli::Runner::Local => crate::sweep::cluster::Runner::Local,
    };
    let files = crate::sweep::cluster::files(a.shards, &a.image, runner, &sweep);
    for (name, text) in &files {
        std::fs::write(a.out.join(name), text)
            .with_context(|| format!("writing {}", a.out.join(name).display()))?;
    }
    let names: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
    println!("wrote {}/{{{}}}", a.out.display(), names.join(","));
    Ok(())
}

/// `swarm compose`: the docker-compose file on stdout.
pub fn compose(a: &ComposeArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.robots > 0, "--robots must be at least 1");
    if a.dds_robots {
        anyhow::ensure!(
            a.robots <= 233,
            "--dds-robots puts robot N on DDS domain N, and domains end at 232: at most 233 robots"
        );
        print!(
            "{}",
            crate::procs::compose::docker_compose_dds(a.robots, a.insecure)?
        );
        return Ok(());
    }
    let ros2 = a.body == BodyKindArg::Ros2;
    anyhow::ensure!(
        !ros2 || a.insecure,
        "--body ros2 needs --insecure in a compose file (its secure variant is not generated yet; swarm run --secure DIR --body ros2 runs secured)"
    );
    anyhow::ensure!(
        a.speed.is_finite() && a.speed > 0.0,
        "--speed must be positive"
    );
    swarm_files::PlanSource::Builtin(a.env.clone()).load()?;
    print!(
        "{}",
        crate::procs::compose::docker_compose(a.robots, a.speed, &a.env, a.insecure, ros2)
    );
    Ok(())
}

/// `swarm certs`.
pub fn certs(a: &CertsArgs) -> anyhow::Result<()> {
    if let Some(crate::cli::CertsAction::Revoke(r)) = &a.action {
        crate::secure::revoke(&r.dir, &r.identity)?;
        println!(
            "revoked {}: the router refuses it from its next start ({}/router/revoked.txt)",
            r.identity,
            r.dir.display()
        );
        return Ok(());
    }
    let m = &a.make;
    let (Some(out), Some(robots)) = (&m.out, m.robots) else {
        anyhow::bail!("swarm certs needs --out DIR and --robots N");
    };
    let mut names = crate::secure::identities(robots);
    if m.bridges {
        names.extend(crate::secure::bridge_identities(robots));
    }
    crate::secure::make_certs(out, &names, &m.hosts, m.days)?;
    println!(
        "wrote {0}/ca/ (the CA: keep it off the robots) and {0}/<identity>/ for router, world, \
         face, observer and robot-0..robot-{1}{3}, valid {2} days; give each process only its own \
         folder (robot-agent --secure {0}/robot-0)",
        out.display(),
        robots.saturating_sub(1),
        m.days,
        if m.bridges {
            format!(" and bridge-0..bridge-{}", robots.saturating_sub(1))
        } else {
            String::new()
        }
    );
    Ok(())
}

/// `swarm report DIR`.
pub fn report(a: &ReportArgs) -> anyhow::Result<()> {
    let p = crate::report::html::write(&a.dir)?;
    println!("wrote {}", p.display());
    Ok(())
}

/// `swarm models path`.
pub fn models_path() -> anyhow::Result<()> {
    println!("{}", face_service::ModelPaths::new(None).dir.display());
    Ok(())
}

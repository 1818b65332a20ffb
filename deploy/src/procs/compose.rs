//! `deploy/docker-compose.yml`, written from the process recipe: the same command lines as
//! `swarm run` and `swarm up`, one service per role, robots scaled by Docker (each takes its id
//! from its container name, so the agent's command has no `--id`). `swarm compose` prints it; a
//! test keeps the checked-in file equal to it.

use super::recipe::{ProcSpec, Recipe, WorldRun};
use std::path::PathBuf;
use swarm_files::PlanSource;

/// The compose file for `robots` robots at `speed` x real time on environment `env`.
pub fn docker_compose(robots: usize, speed: f64, env: &str) -> String {
    let recipe = Recipe {
        // Images to the face service: the whole system, as deployed.
        world_flags: vec!["--perception".into(), "images".into()],
        ..Recipe::new(
            "default",
            "tcp/router:7447",
            PlanSource::Builtin(env.to_string()),
            // Inside the image the binaries are on PATH.
            PathBuf::new(),
            speed,
        )
    };
    let mut router = recipe.router("router", 0, "tcp/0.0.0.0:7447", &[]);
    // The compose network is the user's own: plain TCP there is their explicit choice.
    router.args.push("--insecure".into());
    let world = recipe.world(WorldRun {
        robots,
        seed: 1,
        duration_s: 0.0,
    });
    let face = recipe.face(0);
    let mut robot = recipe.agent(0);
    if let Some(i) = robot.args.iter().position(|a| a == "--id") {
        robot.args.drain(i..i + 2);
    }
    let mut s = format!(
        "# Written by `swarm compose --robots {robots} --speed {speed} --env {env}` from the process recipe\n\
         # (deploy/src/procs/recipe.rs); a test keeps it so. Robots are scaled with\n\
         #   docker compose -f deploy/docker-compose.yml up --scale robot={robots}\n\
         # Each robot takes its id from its container name (<project>-robot-N or <project>_robot_N,\n\
         # found through Docker's DNS). The world's --robots must match the scale. Without Docker,\n\
         # `swarm up` does the same.\n\
         version: \"3.8\"\n\n\
         x-image: &image\n  image: swarm:latest\n  build:\n    context: ..\n    dockerfile: deploy/Dockerfile\n\n\
         services:\n"
    );
    s += &service(
        "router",
        &router,
        &["ports:\n      - \"7447:7447\"".into()],
        None,
    );
    s += &service("world", &world, &[], Some("router"));
    s += "  # Identifies the robots' camera frames; scale it up to share the load.\n";
    s += &service("face", &face, &[], Some("router"));
    s += &service("robot", &robot, &[], Some("router"));
    s.truncate(s.trim_end().len());
    s + "\n"
}

fn service(name: &str, p: &ProcSpec, extra: &[String], depends_on: Option<&str>) -> String {
    let words: Vec<String> = std::iter::once(p.program.display().to_string())
        .chain(p.args.iter().cloned())
        .map(|w| format!("{w:?}"))
        .collect();
    let mut s = format!(
        "  {name}:\n    <<: *image\n    command: [{}]\n",
        words.join(", ")
    );
    for e in extra {
        s += &format!("    {e}\n");
    }
    if let Some(d) = depends_on {
        s += &format!("    depends_on:\n      - {d}\n");
    }
    s + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checked_in_compose_file_is_the_recipes() {
        let file = include_str!("../../docker-compose.yml");
        let generated = docker_compose(12, 5.0, "A");
        assert_eq!(
            file, generated,
            "deploy/docker-compose.yml is stale: run `swarm compose --robots 12 --speed 5 --env A > deploy/docker-compose.yml`"
        );
        assert!(generated.contains("\"robot-agent\", \"--run\", \"default\""));
        assert!(!generated.contains("--id"));
    }
}

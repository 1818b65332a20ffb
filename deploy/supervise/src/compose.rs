//! `deploy/docker-compose.yml`, written from the process recipe: the same command lines as
//! `swarm run` and `swarm up`. `swarm compose` prints it; a test keeps the checked-in file equal to
//! it. By default the swarm is secure: mutual TLS over QUIC and the router's access control, each
//! service mounting only its own identity's folder of `./certs` (`swarm certs --out deploy/certs
//! --host router`), so one service per robot (`robot-0`..), each with its `--id`. `--insecure`
//! writes the plain-TCP variant, whose one `robot` service Docker scales (each container takes its
//! id from its container name).

use super::recipe::{ProcArgs, ProcSpec, Recipe, WorldRun};
use std::path::PathBuf;
use swarm_files::PlanSource;

/// Where the robots' state volume is mounted.
const STATE: &str = "/state";
/// Where each container finds its identity's folder (`/certs/<identity>`).
const CERTS: &str = "/certs";

/// The volume line that mounts `identity`'s folder, and only it.
fn certs_of(identity: &str) -> String {
    format!("volumes:\n      - ./certs/{identity}:{CERTS}/{identity}:ro")
}

/// QUIC (mutual TLS) unless `insecure`.
fn protocol_of(insecure: bool) -> &'static str {
    if insecure {
        "tcp"
    } else {
        swarm_zenoh::secure::SECURE_PROTOCOL
    }
}

/// The recipe every service of a compose file comes from: the router at `router:7447`, the
/// certificates under `/certs` unless `insecure`, the binaries on the image's PATH.
fn compose_recipe(plan: PlanSource, speed: f64, insecure: bool) -> Recipe {
    Recipe {
        secure: (!insecure).then(|| PathBuf::from(CERTS)),
        ..Recipe::new(
            "default",
            &format!("{}/router:7447", protocol_of(insecure)),
            plan,
            PathBuf::new(),
            speed,
        )
    }
}

/// The router listening on every address: plain when asked for, else with its own folder and
/// access control for `robots`.
fn compose_router(recipe: &Recipe, robots: usize, insecure: bool) -> ProcSpec {
    let listen = format!("{}/0.0.0.0:7447", protocol_of(insecure));
    let mut router = recipe.router("router", 0, &listen, &[]);
    if let ProcArgs::Router(r) = &mut router.args {
        if insecure {
            // Asked for: plain TCP on the compose network.
            r.insecure = true;
        } else {
            r.secure = Some(PathBuf::from(CERTS).join("router"));
            r.robots = robots;
        }
    }
    router
}

/// The router's service: its port published (QUIC is UDP) and, when secure, its own folder.
fn router_service(router: &ProcSpec, insecure: bool) -> String {
    let port = if insecure {
        "7447:7447"
    } else {
        "7447:7447/udp"
    };
    let mut extra = vec![format!("ports:\n      - \"{port}\"")];
    extra.extend(volumes_of("router", insecure));
    service("router", router, &extra, None)
}

/// The volume lines of a service that needs only its identity's folder (none when `insecure`).
fn volumes_of(identity: &str, insecure: bool) -> Vec<String> {
    (!insecure)
        .then(|| certs_of(identity))
        .into_iter()
        .collect()
}

/// The compose file for `robots` robots at `speed` x real time on environment `env`; with
/// `ros2`, the world poses as ROS 2 TurtleBots and the robots speak only ROS 2 to it.
pub fn docker_compose(robots: usize, speed: f64, env: &str, insecure: bool, ros2: bool) -> String {
    let mut recipe = compose_recipe(PlanSource::Builtin(env.to_string()), speed, insecure);
    // Images to the face service: the whole system, as deployed.
    recipe.world.sim.perception = world_service::PerceptionKind::Images;
    recipe.world.ros2 = ros2;
    if ros2 {
        recipe.agent.body = robot_agent::cli::BodyKind::Ros2;
    }
    let router = compose_router(&recipe, robots, insecure);
    let volumes = |identity: &str| volumes_of(identity, insecure);
    let world = recipe.world(WorldRun {
        robots,
        seed: 1,
        duration_s: 0.0,
    });
    let face = recipe.face(0);
    let mut s = header(robots, speed, env, insecure, ros2);
    s += &router_service(&router, insecure);
    s += &service("world", &world, &volumes("world"), Some("router"));
    s += "  # Identifies the robots' camera frames; scale it up to share the load.\n";
    s += &service("face", &face, &volumes("face"), Some("router"));
    // Records survive a container's restart: one named volume, a file per robot id.
    let state = format!("robot-state:{STATE}");
    if insecure {
        // One service that Docker scales: each container finds its own id.
        let mut agent = recipe.agent_args(0, &recipe.endpoint);
        agent.id = None;
        agent.state_dir = Some(PathBuf::from(STATE));
        let extra = vec![format!("volumes:\n      - {state}")];
        s += &service("robot", &recipe.agent_proc(agent), &extra, Some("router"));
    } else {
        for id in 0..robots {
            let mut agent = recipe.agent_args(id, &recipe.endpoint);
            agent.state_dir = Some(PathBuf::from(STATE));
            let name = format!("robot-{id}");
            let extra = vec![format!("{}\n      - {state}", certs_of(&name))];
            s += &service(&name, &recipe.agent_proc(agent), &extra, Some("router"));
        }
    }
    s += "volumes:\n  robot-state: {}\n";
    s
}

/// The compose file for `robots` real ROS 2 robots that keep DDS: no simulated world; per robot
/// a `bridge-<id>` (`swarm-ros2-bridge`, on the host's network where DDS discovery reaches the
/// robots, robot `id` on DDS domain `id`) and its agent, which speaks the bridge's keys. The
/// bridges reach the router through its published port. Secure unless `insecure`: each bridge
/// is `bridge-<id>` (`swarm certs --bridges`), which the router keeps to its robot's topics.
pub fn docker_compose_dds(robots: usize, insecure: bool) -> anyhow::Result<String> {
    let proto = protocol_of(insecure);
    let mut recipe = compose_recipe(PlanSource::Builtin("A".into()), 1.0, insecure);
    recipe.agent.body = robot_agent::cli::BodyKind::Ros2;
    recipe.agent.ros2.graph.keys = swarm_ros2::cli::KeysArg::Bridge;
    let router = compose_router(&recipe, robots, insecure);
    let volumes = |identity: &str| volumes_of(identity, insecure);
    let flags = if insecure { " --insecure" } else { "" };
    let layout = if insecure {
        "# Plain TCP: keep this network yours.\n".to_string()
    } else {
        format!(
            "# Mutual TLS over QUIC and access control per role: make the certificates first,\n\
             #   swarm certs --out deploy/certs --robots {robots} --bridges --host router\n\
             # Each service mounts only its own identity's folder; bridge-N may speak only robotN's topics.\n"
        )
    };
    let mut s = format!(
        "# Written by `swarm compose --robots {robots} --dds-robots{flags}` from the process recipe\n\
         # (deploy/supervise/src/recipe.rs): real ROS 2 robots that keep DDS, no simulated world.\n\
         # Robot N runs its ROS 2 stack on ROS_DOMAIN_ID=N, its topics un-namespaced (scan, odom,\n\
         # cmd_vel, camera/image_raw/compressed); bridge-N (host network, so DDS discovery reaches\n\
         # the robots) puts them on Zenoh as robotN/<topic>, and robot-N's agent drives it. The\n\
         # bridges reach the router through its published port.\n\
         {layout}\
         version: \"3.8\"\n\n\
         x-image: &image\n  image: swarm:latest\n  build:\n    context: ..\n    dockerfile: deploy/Dockerfile\n\n\
         services:\n"
    );
    s += &router_service(&router, insecure);
    s += "  # Identifies the robots' camera frames; scale it up to share the load.\n";
    s += &service("face", &recipe.face(0), &volumes("face"), Some("router"));
    let state = format!("robot-state:{STATE}");
    for id in 0..robots {
        let bridge = recipe.bridge(id, &format!("{proto}/127.0.0.1:7447"))?;
        let mut extra = vec!["network_mode: host".to_string()];
        extra.extend(volumes(&format!("bridge-{id}")));
        s += &service(&format!("bridge-{id}"), &bridge, &extra, Some("router"));
        let name = format!("robot-{id}");
        let mut agent = recipe.agent_args(id, &recipe.endpoint);
        agent.state_dir = Some(PathBuf::from(STATE));
        let extra = vec![if insecure {
            format!("volumes:\n      - {state}")
        } else {
            format!("{}\n      - {state}", certs_of(&name))
        }];
        s += &service(&name, &recipe.agent_proc(agent), &extra, Some("router"));
    }
    s += "volumes:\n  robot-state: {}\n";
    Ok(s)
}

/// The file's opening comment and shared image.
fn header(robots: usize, speed: f64, env: &str, insecure: bool, ros2: bool) -> String {
    let flags = format!(
        "{}{}",
        if insecure { " --insecure" } else { "" },
        if ros2 { " --body ros2" } else { "" }
    );
    let layout = if insecure {
        format!(
            "# Plain TCP on the compose network (--insecure): anyone on it can drive the robots.\n\
             # Robots are scaled with\n\
             #   docker compose -f deploy/docker-compose.yml up --scale robot={robots}\n\
             # Each robot takes its id from its container name (<project>-robot-N or <project>_robot_N,\n\
             # found through Docker's DNS). The world's --robots must match the scale.\n"
        )
    } else {
        format!(
            "# Mutual TLS over QUIC and access control per role: make the certificates first,\n\
             #   swarm certs --out deploy/certs --robots {robots} --host router\n\
             # Each service mounts only its own identity's folder (deploy/certs/ca/ stays out), so\n\
             # each robot is its own service, robot-0..robot-{}.\n",
            robots.saturating_sub(1)
        )
    };
    format!(
        "# Written by `swarm compose --robots {robots} --speed {speed} --env {env}{flags}` from the process recipe\n\
         # (deploy/supervise/src/recipe.rs); a test keeps it so. Without Docker, `swarm up` does the same.\n\
         {layout}\
         version: \"3.8\"\n\n\
         x-image: &image\n  image: swarm:latest\n  build:\n    context: ..\n    dockerfile: deploy/Dockerfile\n\n\
         services:\n"
    )
}

fn service(name: &str, p: &ProcSpec, extra: &[String], depends_on: Option<&str>) -> String {
    let (program, args) = p.argv().expect("the recipe's flags are plain data");
    let words: Vec<String> = std::iter::once(program.display().to_string())
        .chain(args)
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
    use robot_agent::cli::AgentArgs;
    use world_service::cli::WorldArgs;

    /// Service `name`'s command in a compose file, program first.
    fn command_of(name: &str, text: &str) -> Vec<String> {
        let line = text
            .lines()
            .skip_while(|l| l.trim() != format!("{name}:"))
            .find(|l| l.trim_start().starts_with("command:"))
            .unwrap_or_else(|| panic!("no {name} command"));
        let list = line.split_once('[').unwrap().1.trim_end_matches(']');
        list.split(", ")
            .map(|w| w.trim_matches('"').to_string())
            .collect()
    }

    #[test]
    fn the_checked_in_compose_file_is_the_recipes() {
        let file = include_str!("../../docker-compose.yml");
        let generated = docker_compose(12, 5.0, "A", false, false);
        assert_eq!(
            file, generated,
            "deploy/docker-compose.yml is stale: run `swarm compose --robots 12 --speed 5 --env A > deploy/docker-compose.yml`"
        );
        // Each service's command is its binary's flags, parsed back to what the recipe meant.
        let command = |name: &str, text: &str| command_of(name, text)[1..].to_vec();
        let robot: AgentArgs = swarm_args::parse_bare(&command("robot-3", &generated)).unwrap();
        assert_eq!(robot.id, Some(3));
        assert_eq!(robot.swarm.run, "default");
        assert_eq!(
            robot.state_dir.as_deref(),
            Some(std::path::Path::new(STATE))
        );
        assert!(generated.contains("robot-state:/state"));
        // Each service has its own identity's folder, and only it.
        assert_eq!(
            robot.zenoh.secure.as_deref(),
            Some(std::path::Path::new("/certs/robot-3"))
        );
        assert!(generated.contains("./certs/robot-3:/certs/robot-3:ro"));
        assert!(!generated.contains("./certs:") && !generated.contains("./certs/ca"));
        assert_eq!(robot.zenoh.connect, ["quic/router:7447"]);
        let world: WorldArgs = swarm_args::parse_bare(&command("world", &generated)).unwrap();
        assert_eq!((world.robots, world.speed), (12, 5.0));
        assert_eq!(world.sim.perception, world_service::PerceptionKind::Images);
        assert!(!generated.contains("--insecure") && !generated.contains("tcp/"));
        let plain = docker_compose(12, 5.0, "A", true, false);
        assert!(plain.contains("--insecure") && !plain.contains("/certs"));
        let scaled: AgentArgs = swarm_args::parse_bare(&command("robot", &plain)).unwrap();
        assert_eq!(scaled.id, None, "each container finds its own id");
        let ros2 = docker_compose(12, 5.0, "A", true, true);
        let world: WorldArgs = swarm_args::parse_bare(&command("world", &ros2)).unwrap();
        let robot: AgentArgs = swarm_args::parse_bare(&command("robot", &ros2)).unwrap();
        assert!(world.ros2 && robot.body == robot_agent::cli::BodyKind::Ros2);
    }

    /// Real DDS robots: a bridge and an agent per robot, no world; each command parses back to
    /// what it means (robot 3's bridge on domain 3 writing `robot3/...`, its agent reading the
    /// bridge's keys in namespace `robot3`).
    #[test]
    fn dds_robots_get_a_bridge_each() {
        let dds = docker_compose_dds(4, true).unwrap();
        assert!(!dds.contains("  world:"), "no simulated world: {dds}");
        let command = |name: &str| command_of(name, &dds);
        let bridge = command("bridge-3");
        assert_eq!(bridge[0], "swarm-ros2-bridge");
        let b: swarm_args::bridge_flags::BridgeArgs = swarm_args::parse_bare(&bridge[1..]).unwrap();
        assert_eq!(
            (b.namespace.as_str(), b.domain, b.zenoh.connect.clone()),
            ("robot3", Some(3), vec!["tcp/127.0.0.1:7447".to_string()])
        );
        let agent: AgentArgs = swarm_args::parse_bare(&command("robot-3")[1..]).unwrap();
        assert_eq!(agent.id, Some(3));
        assert_eq!(agent.body, robot_agent::cli::BodyKind::Ros2);
        assert_eq!(agent.ros2.graph.keys, swarm_ros2::cli::KeysArg::Bridge);
        assert_eq!(agent.ros2.namespace(protocol::RobotId(3)), "/robot3");
        assert_eq!(dds.matches("network_mode: host").count(), 4);
        assert!(!dds.contains("/certs"));
    }

    /// Secure DDS robots: each bridge is `bridge-<id>` with its own folder and reaches the router
    /// over QUIC at loopback (the router's certificate names it); each agent has its own folder.
    #[test]
    fn secure_dds_robots_bridge_as_their_own_identity() {
        let dds = docker_compose_dds(4, false).unwrap();
        let command = |name: &str| command_of(name, &dds);
        let b: swarm_args::bridge_flags::BridgeArgs =
            swarm_args::parse_bare(&command("bridge-2")[1..]).unwrap();
        assert_eq!(b.identity().unwrap(), "bridge-2");
        assert_eq!(
            (b.zenoh.secure.as_deref(), b.zenoh.connect.clone()),
            (
                Some(std::path::Path::new("/certs/bridge-2")),
                vec!["quic/127.0.0.1:7447".to_string()]
            )
        );
        assert!(dds.contains("./certs/bridge-2:/certs/bridge-2:ro"));
        let agent: AgentArgs = swarm_args::parse_bare(&command("robot-2")[1..]).unwrap();
        assert_eq!(
            agent.zenoh.secure.as_deref(),
            Some(std::path::Path::new("/certs/robot-2"))
        );
        assert!(dds.contains("./certs/robot-2:/certs/robot-2:ro"));
        assert!(!dds.contains("--insecure") && !dds.contains("tcp/"));
        assert!(!dds.contains("./certs:") && !dds.contains("./certs/ca"));
        assert!(dds.contains("--bridges"));
    }
}

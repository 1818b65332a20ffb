//! `swarm-ros2-bridge`: eclipse-zenoh's zenoh-bridge-ros2dds as a binary of the project. The
//! bridge's binary is not published; its plugin is, and this loads it statically, with the
//! swarm's own Zenoh flags (`--connect`, `--secure`, ...) and the few ROS settings a robot needs.
//! A robot that keeps DDS runs one of these beside its ROS 2 stack; its topics then appear on
//! Zenoh under `<namespace>/<topic>`, which `robot-agent --body ros2 --ros-keys bridge` speaks.

use anyhow::Context;
use clap::Parser;
use swarm_args::bridge_flags::BridgeArgs;
use swarm_zenoh::ZenohSession;
use zenoh::internal::{plugins::PluginsManager, runtime::RuntimeBuilder};

fn main() -> std::process::ExitCode {
    let args = BridgeArgs::parse();
    // The plugin reads ROS_DISTRO once, for the type hashes of `ros_discovery_info`: set before
    // any thread exists.
    std::env::set_var("ROS_DISTRO", args.ros_distro.as_str());
    swarm_zenoh::init_logging();
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: starting the async runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    swarm_zenoh::exit_code(runtime.block_on(run(args)))
}

async fn run(args: BridgeArgs) -> anyhow::Result<()> {
    // Under --secure the bridge is its robot's (`bridge-<id>` for namespace `robot<id>`).
    let zenoh = if args.zenoh.secure.is_some() {
        args.zenoh.identified_as(&args.identity()?)?
    } else {
        args.zenoh.clone()
    };
    let mut config = zenoh.config()?;
    let set = |c: &mut zenoh::Config, key: &str, value: String| {
        c.insert_json5(key, &value)
            .map_err(|e| anyhow::anyhow!("bridge config {key} = {value}: {e}"))
    };
    for (key, value) in args.plugin_settings()? {
        set(&mut config, &format!("plugins/ros2dds/{key}"), value)?;
    }
    // What the published bridge always sets: timestamps (its transient-local caches need them),
    // the admin space (where each route announces its ROS type) and plugin loading.
    set(&mut config, "timestamping/enabled", "true".into())?;
    set(&mut config, "adminspace/enabled", "true".into())?;
    set(&mut config, "plugins_loading/enabled", "true".into())?;

    let mut plugins = PluginsManager::static_plugins_only();
    plugins.declare_static_plugin::<zenoh_plugin_ros2dds::ROS2Plugin, &str>("ros2dds", true);
    let mut runtime = RuntimeBuilder::new(config)
        .plugins_manager(plugins)
        .build()
        .await
        .map_err(|e| anyhow::anyhow!("building the bridge's zenoh runtime: {e}"))?;
    runtime
        .start()
        .await
        .map_err(|e| anyhow::anyhow!("starting the bridge (ROS 2 plugin): {e}"))?;
    tracing::info!(
        namespace = %args.namespace,
        domain = ?args.domain,
        distro = args.ros_distro.as_str(),
        connect = ?args.zenoh.connect,
        "bridging DDS and zenoh"
    );
    swarm_zenoh::shutdown_signal().await;
    runtime
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the bridge: {e}"))
        .context("shutting down")
}

//! `nosecap node`: run the ROS 2 node. Everything after `node` is a ROS 2 command line
//! (`--ros-args ...`, as `ros2 run` and launch_ros pass it); the DDS settings come from the
//! environment (`ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_STATIC_PEERS`).

use super::InputError;
use crate::ros::{self, args, dds::DdsEnv, NodeSetup};
use anyhow::Context as _;

/// Arguments of `nosecap node`.
#[derive(Debug, clap::Args)]
#[command(after_help = "ROS arguments (rcl syntax):
  --ros-args -r __node:=NAME -r __ns:=/NS -r from:=to -p name:=value --params-file FILE
             --log-level [logger:=]LEVEL -e ENCLAVE --disable-stdout-logs --disable-rosout-logs
Parameters: time_scale step duration integrator vehicle frame_id child_frame_id publish_every
            use_sim_time (see config/nosecap.params.yaml)
Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST|SUBNET|OFF, ROS_STATIC_PEERS")]
pub struct Args {
    /// Record the node's inputs and outputs into this new rosbag2 bag directory (MCAP); SIGINT or
    /// SIGTERM closes it; after a SIGKILL, `nosecap bag recover` restores it to its last chunk.
    #[arg(long, value_name = "DIR")]
    pub record: Option<std::path::PathBuf>,
    /// The ROS 2 command line: `--ros-args ...` blocks.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub rest: Vec<String>,
}

/// The external libraries' own logs (RustDDS, ros2-client) on stderr, errors only, as
/// `--enable-external-lib-logs` (the default) asks; `RUST_LOG` overrides the filter.
pub(crate) fn external_lib_logs(enabled: bool, quiet_modules: &[&str]) {
    use std::io::IsTerminal;
    if !enabled {
        return;
    }
    let filter = std::env::var("RUST_LOG").unwrap_or_else(|_| {
        let mut f = "error,ros2_client::rosout=off".to_string();
        for m in quiet_modules {
            f.push_str(&format!(",{m}=off"));
        }
        f
    });
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(filter))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// A future that resolves on SIGINT or SIGTERM. The handlers are installed by this call (inside
/// the runtime), so a signal that arrives before the future is first polled is not lost.
pub(crate) fn shutdown_signal() -> std::io::Result<impl std::future::Future<Output = ()>> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate())?;
        let mut int = signal(SignalKind::interrupt())?;
        Ok(async move {
            tokio::select! {
                _ = term.recv() => {}
                _ = int.recv() => {}
            }
        })
    }
    #[cfg(not(unix))]
    {
        Ok(async {
            let _ = tokio::signal::ctrl_c().await;
        })
    }
}

/// Run `nosecap node`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    let parsed = args::parse(&args.rest).map_err(|e| InputError(e.to_string()))?;
    if !parsed.user.is_empty() {
        return Err(InputError(format!(
            "unexpected argument(s) {:?}: `nosecap node` takes only ROS arguments \
             (start them with --ros-args)",
            parsed.user
        ))
        .into());
    }
    let mut setup = NodeSetup::from_ros_args(&parsed.ros).map_err(|e| InputError(e.to_string()))?;
    if let Some(dir) = &args.record {
        if dir.exists() {
            return Err(InputError(format!(
                "--record {}: already exists (a recording makes a new bag directory)",
                dir.display()
            ))
            .into());
        }
        setup.record = Some(dir.clone());
    }
    let env = DdsEnv::from_env().map_err(|e| InputError(e.to_string()))?;
    external_lib_logs(parsed.ros.external_lib_logs, &[]);
    if let Some(enclave) = &parsed.ros.enclave {
        eprintln!(
            "[WARN] enclave '{enclave}' ignored: this build of nosecap has no DDS Security \
             (ros2-client's `security` feature is off)"
        );
    }
    for note in &env.notes {
        eprintln!("[WARN] {note}");
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(async {
        let shutdown = shutdown_signal().context("cannot install the SIGINT/SIGTERM handlers")?;
        let context = env.context().map_err(|e| {
            anyhow::anyhow!(
                "cannot create the DDS participant ({}): {e}",
                env.describe()
            )
        })?;
        ros::run(context, setup, shutdown).await?;
        anyhow::Ok(())
    })?;
    Ok(0)
}

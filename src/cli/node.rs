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
            managed (at start only: -p managed:=true makes a lifecycle node, unconfigured until
            ~/change_state configures and activates it)
Environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST|SUBNET|OFF, ROS_STATIC_PEERS")]
pub struct Args {
    /// Record the node's inputs and outputs into this new rosbag2 bag directory (MCAP); SIGINT or
    /// SIGTERM closes it; after a SIGKILL, `nosecap bag recover` restores it to its last chunk.
    #[arg(long, value_name = "DIR")]
    pub record: Option<std::path::PathBuf>,
    /// How --record writes its bag.
    #[command(flatten)]
    pub bag: super::bag_args::BagWriteArgs,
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
        setup.record_options = args.bag.options(setup.record_options.clone())?;
    }
    let env = DdsEnv::from_env().map_err(|e| InputError(e.to_string()))?;
    external_lib_logs(parsed.ros.external_lib_logs, &[]);
    let security = security_request(parsed.ros.enclave.as_deref(), |k| std::env::var(k).ok())?;
    for note in &env.notes {
        eprintln!("[WARN] {note}");
    }
    no_fastbins();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(async {
        let shutdown = shutdown_signal().context("cannot install the SIGINT/SIGTERM handlers")?;
        let context = match &security {
            Some(enclave_dir) => secure_context(&env, enclave_dir)?,
            None => env.context().map_err(|e| {
                anyhow::anyhow!(
                    "cannot create the DDS participant ({}): {e}",
                    env.describe()
                )
            })?,
        };
        ros::run(context, setup, shutdown).await?;
        anyhow::Ok(())
    })?;
    Ok(0)
}

/// Turn off glibc malloc's fastbins for this process (`mallopt(M_MXFAST, 0)`), unless
/// `GLIBC_TUNABLES` sets `glibc.malloc.mxfast` itself (then the user's value holds).
///
/// With fastbins, the small blocks every DDS sample allocates and frees pile up unmerged until a
/// large free or allocation consolidates them all at once (`malloc_consolidate`). In the node
/// that came as one 2.2 ms stall of its main thread a few seconds into a stream of commands
/// (profiled, see the README's node-latency section), right between taking a command and
/// writing its first `cap_pose`. Without fastbins a freed block is merged when freed; the
/// per-thread cache (tcache) still serves the hot small sizes.
fn no_fastbins() {
    if std::env::var("GLIBC_TUNABLES").is_ok_and(|t| t.contains("glibc.malloc.mxfast")) {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt takes no pointers and only changes an allocator setting (glibc makes it
    // thread-safe); it runs before the runtime and the DDS threads start.
    unsafe {
        libc::mallopt(libc::M_MXFAST, 0);
    }
}

/// DDS Security as rcl reads it: `ROS_SECURITY_ENABLE=true` turns it on; the enclave is
/// `ROS_SECURITY_ENCLAVE_OVERRIDE` if set, else `--enclave`, else `/`; its files are in
/// `$ROS_SECURITY_KEYSTORE/enclaves/<enclave>`; `ROS_SECURITY_STRATEGY=Enforce` refuses to start
/// without them, anything else (Permissive) warns and runs unsecured. Returns the enclave
/// directory when the participant must be secured.
pub(crate) fn security_request(
    enclave_arg: Option<&str>,
    get: impl Fn(&str) -> Option<String>,
) -> anyhow::Result<Option<std::path::PathBuf>> {
    let enabled = get("ROS_SECURITY_ENABLE").is_some_and(|v| v == "true");
    let enforce = get("ROS_SECURITY_STRATEGY").is_some_and(|v| v == "Enforce");
    if !enabled {
        if let Some(enclave) = enclave_arg {
            eprintln!(
                "[WARN] enclave '{enclave}' has no effect: ROS_SECURITY_ENABLE is not 'true'"
            );
        }
        return Ok(None);
    }
    let refuse = |why: String| -> anyhow::Result<Option<std::path::PathBuf>> {
        if enforce {
            Err(InputError(format!("ROS_SECURITY_STRATEGY=Enforce: {why}")).into())
        } else {
            eprintln!(
                "[WARN] {why}; running without DDS Security (ROS_SECURITY_STRATEGY is not Enforce)"
            );
            Ok(None)
        }
    };
    if !cfg!(feature = "security") {
        return refuse(
            "ROS_SECURITY_ENABLE=true but this build of nosecap has no DDS Security \
             (build it with `--features security`)"
                .into(),
        );
    }
    let enclave = get("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .or_else(|| enclave_arg.map(str::to_string))
        .unwrap_or_else(|| "/".into());
    let Some(keystore) = get("ROS_SECURITY_KEYSTORE") else {
        return refuse("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set".into());
    };
    let dir = std::path::Path::new(&keystore)
        .join("enclaves")
        .join(enclave.trim_start_matches('/'));
    if !dir.is_dir() {
        return refuse(format!(
            "enclave '{enclave}': no directory {}",
            dir.display()
        ));
    }
    Ok(Some(dir))
}

/// A participant with the node's discovery settings and the enclave's credentials.
#[cfg(feature = "security")]
fn secure_context(
    env: &DdsEnv,
    enclave_dir: &std::path::Path,
) -> anyhow::Result<ros2_client::Context> {
    use crate::ros::dds::SecurityError;
    env.secure_context(enclave_dir).map_err(|e| match e {
        // Refused credentials are the user's input: exit status 2.
        SecurityError::Credentials { .. } => InputError(e.to_string()).into(),
        SecurityError::Context(_) => anyhow::Error::new(e),
    })
}

#[cfg(not(feature = "security"))]
fn secure_context(
    _env: &DdsEnv,
    _enclave_dir: &std::path::Path,
) -> anyhow::Result<ros2_client::Context> {
    // security_request() returns no enclave in a build without the feature.
    Err(InputError("this build of nosecap has no DDS Security".into()).into())
}

#[cfg(test)]
mod tests {
    use super::security_request;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn security_follows_rcl_rules() {
        assert_eq!(security_request(Some("/nosecap"), env(&[])).unwrap(), None);
        let e = security_request(
            None,
            env(&[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_STRATEGY", "Enforce"),
            ]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("Enforce"), "{e}");
        // Permissive: warns and runs unsecured.
        assert_eq!(
            security_request(None, env(&[("ROS_SECURITY_ENABLE", "true")])).unwrap(),
            None
        );
    }

    #[cfg(feature = "security")]
    #[test]
    fn the_enclave_directory_is_found_as_rcl_finds_it() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("enclaves/over")).unwrap();
        let ks = dir.path().to_string_lossy().into_owned();
        let got = security_request(
            Some("/nosecap"),
            env(&[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_KEYSTORE", &ks),
                ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/over"),
            ]),
        )
        .unwrap();
        assert_eq!(got, Some(dir.path().join("enclaves/over")));
    }
}

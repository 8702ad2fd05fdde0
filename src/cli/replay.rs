//! `nosecap replay INPUT -o OUTPUT [--ros-args ...]`: the arguments of
//! [`crate::pipeline::replay()`] (parameters, params files and remapping as for `nosecap node`)
//! and its report on stdout.

use super::InputError;
use crate::bag::writer::WriterOptions;
use crate::pipeline::replay::{replay, ReplayError, ReplayOptions, ReplayTopics};
use crate::ros::{args, params::NodeParams, NodeSetup};
use std::path::PathBuf;

/// Arguments of `nosecap replay`.
#[derive(Debug, clap::Args)]
#[command(after_help = "ROS arguments as for `nosecap node`:
  --ros-args -p name:=value --params-file FILE -r booster_state:=/x -r __ns:=/NS
Parameters used: step duration integrator vehicle frame_id child_frame_id publish_every.
Replay always runs as fast as possible in bag time (time_scale is not used) and follows /clock
when the input has it (as a use_sim_time node under `ros2 bag play --clock`).")]
pub struct Args {
    /// Input bag: a bag directory, a .mcap or a .db3 file.
    pub input: PathBuf,
    /// Output bag directory (created; must not exist).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// How the output bag is written.
    #[command(flatten)]
    pub bag: super::bag_args::BagWriteArgs,
    /// Write only the node's outputs (by default the inputs are copied too).
    #[arg(long)]
    pub no_inputs: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also write the per-separation results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// `--ros-args ...` blocks.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub rest: Vec<String>,
}

/// Parameters and topic names from the ROS arguments, exactly as the node takes them
/// ([`NodeSetup::from_ros_args`]); also the overrides that name no parameter.
pub fn setup(rest: &[String]) -> Result<(NodeParams, ReplayTopics, Vec<String>), InputError> {
    let parsed = args::parse(rest).map_err(|e| InputError(e.to_string()))?;
    if !parsed.user.is_empty() {
        return Err(InputError(format!(
            "unexpected argument(s) {:?}: after INPUT and -o OUTPUT, `nosecap replay` takes ROS arguments (start them with --ros-args)",
            parsed.user
        )));
    }
    let node = NodeSetup::from_ros_args(&parsed.ros).map_err(|e| InputError(e.to_string()))?;
    let topics =
        ReplayTopics::resolve(|name| node.topic(name)).map_err(|e| InputError(e.to_string()))?;
    Ok((node.params, topics, node.ignored_overrides))
}

/// Run `nosecap replay`.
pub fn run(a: Args) -> anyhow::Result<u8> {
    let (params, topics, ignored) = setup(&a.rest)?;
    for name in ignored {
        eprintln!("[WARN] parameter '{name}' is not a parameter of nosecap; ignored");
    }
    let options = ReplayOptions {
        engine: params.engine,
        topics,
        copy_inputs: !a.no_inputs,
        writer: a.bag.options(WriterOptions::default())?,
    };
    let bar = indicatif::ProgressBar::hidden();
    let show = !a.quiet;
    let mut progress = |done: u64, total: u64| {
        if show && total >= 20_000 && bar.is_hidden() && done < total {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_length(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} messages ({per_sec})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
        }
        bar.set_position(done);
    };
    let report = replay(&a.input, &a.output, &options, &mut progress).map_err(|e| match e {
        ReplayError::Input { .. } => anyhow::Error::new(InputError(e.to_string())),
        ReplayError::Bag(b) => match b {
            crate::bag::BagError::WriteFailed { .. } => anyhow::Error::new(b),
            other => anyhow::Error::new(InputError(other.to_string())),
        },
    })?;
    bar.finish_and_clear();
    for w in &report.warnings {
        eprintln!("[WARN] {w}");
    }
    for s in &report.separations {
        println!("{}", crate::pipeline::bag_time::summary_line(s));
    }
    for r in &report.rejected {
        println!(
            "separation {} at {}.{:09} s: REJECTED: {}",
            r.command_id,
            r.at_ns / 1_000_000_000,
            r.at_ns % 1_000_000_000,
            r.detail
        );
    }
    println!(
        "{} input messages ({} used) -> {} messages in {}",
        report.input_messages,
        report.used_messages,
        report.output.message_count,
        report.output.dir.display()
    );
    if let Some(path) = &a.json {
        let v = serde_json::json!({
            "separations": report.separations,
            "rejected": report.rejected,
            "repeated": report.repeated,
            "input_messages": report.input_messages,
            "output_messages": report.output.message_count,
            "warnings": report.warnings,
        });
        std::fs::write(path, serde_json::to_string_pretty(&v)?)
            .map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    }
    Ok(0)
}

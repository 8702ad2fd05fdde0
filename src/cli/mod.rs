//! The command line: one file per subcommand, each with its clap `Args` and a `run` function.
//! `main.rs` only parses and maps the outcome to an exit status. What several commands share
//! lives once: the case options (`case_args`), the grid of conditions (`grid_args`), the bag
//! writer options (`bag_args`), the analysis commands' campaign options (`campaign_args`) and
//! their output (`output`).
//!
//! Exit status: 0 success; 1 a run that completed with a failure to report (e.g. a test
//! scenario that did not meet its expectation); 2 bad input (arguments, files, values).

pub mod bag;
pub mod bag_args;
pub mod campaign_args;
pub mod case_args;
pub mod demo;
pub mod dispersion;
pub mod grid_args;
pub mod node;
pub mod output;
pub mod reliability;
pub mod replay;
pub mod simulate;
pub mod sweep;

use clap::{Parser, Subcommand};

/// nosecap: the NASA MSFC NOSECAP nose-cap separation model as a CLI and a ROS 2 Jazzy node.
#[derive(Debug, Parser)]
#[command(name = "nosecap", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one separation case and print NOSECAP's printout, a CSV time history or JSON.
    Simulate(simulate::Args),
    /// Run the ROS 2 node.
    Node(node::Args),
    /// Replay a bag of booster state and separation commands through the model into a new bag.
    Replay(replay::Args),
    /// Minimum separation velocity over a grid of case inputs.
    Sweep(sweep::Args),
    /// Monte Carlo dispersion of the separation.
    Dispersion(dispersion::Args),
    /// Smallest DV meeting a reliability at a confidence, with the p_contact(DV) curve.
    Reliability(reliability::Args),
    /// Inspect, recover and make rosbag2 bags.
    Bag(bag::Args),
    /// Start the node and a scenario driver over loopback DDS (run 0464, sled and afterbody).
    Demo(demo::Args),
}

/// An error that maps to exit status 2 (bad input): arguments, files, values.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// An analysis error at the command line: bad input maps to exit status 2.
pub(crate) fn cli_error(e: crate::analysis::AnalysisError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        anyhow::Error::new(e)
    }
}

/// Run a parsed command line; returns the process exit status.
pub fn run(cli: Cli) -> anyhow::Result<u8> {
    match cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Node(a) => node::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Dispersion(a) => dispersion::run(a),
        Command::Reliability(a) => reliability::run(a),
        Command::Bag(a) => bag::run(a),
        Command::Demo(a) => demo::run(a),
    }
}

//! # nosecap
//!
//! The NASA MSFC NOSECAP model of the Space Shuttle SRB nose-cap separation, as a library, a CLI
//! and a ROS 2 Jazzy node.
//!
//! ## Layout
//! - [`model`]: the physics, pure and deterministic (no I/O, no async, no ROS types): vehicle
//!   data, aerodynamic tables, atmosphere, equations of motion, integrators, the drogue-pack
//!   envelope, and the one [`model::Separation`] stepper that every front end drives.
//! - [`config`]: reading and validating vehicle, case, DCAP and scenario files; NOSECAP's
//!   printout.
//! - [`msgs`]: the `nosecap_msgs` and standard ROS 2 message types, CDR, type hashes, and the
//!   mapping of the stepper's samples to the node's messages.
//! - [`engine`]: booster state and commands in, the node's messages out, in one order, with the
//!   node's topic table as data and the step schedule; no DDS, no clock, no I/O. The node,
//!   replay, the demo and `bag make` drive it.
//! - [`ros`]: the ROS 2 node, a thin shell around the engine: DDS wiring, `--ros-args`,
//!   parameters, clocks, pacing, recording.
//! - [`bag`]: the rosbag2 container (MCAP, sqlite3, metadata, recovery); it knows no node.
//! - [`analysis`]: sweeps, dispersions, reliability campaigns and plots.
//! - [`cli`]: one file per subcommand.
//!
//! Data flows one way: inputs -> validated config -> stepper -> engine -> DDS/bag/plot; no
//! module depends on one above it (`.ci/module_cycles.py` checks the `use crate::` lines).

pub mod analysis;
pub mod bag;
pub mod cli;
pub mod config;
pub mod engine;
pub mod model;
pub mod msgs;
pub mod ros;

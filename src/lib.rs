//! # nosecap
//!
//! The NASA MSFC NOSECAP model of the Space Shuttle SRB nose-cap separation, as a library, a CLI
//! and a ROS 2 Jazzy node.
//!
//! ## Layout
//! - [`model`]: the physics, pure and deterministic (no I/O, no async, no ROS types): vehicle
//!   data, aerodynamic tables, atmosphere, equations of motion, integrators, the drogue-pack
//!   envelope, and the one [`model::Separation`] stepper that every front end drives.
//! - [`config`]: reading and validating vehicle, case and DCAP files; the legacy report.
//! - [`msgs`]: the `nosecap_msgs` and standard ROS 2 message types, CDR, type hashes.
//! - [`ros`]: the ROS 2 node, a thin shell around the stepper.
//! - [`bag`]: rosbag2 MCAP and sqlite3 bags; replay.
//! - [`analysis`]: sweeps, dispersions and plots.
//!
//! Data flows one way: inputs -> validated config -> stepper -> samples/events -> outputs.

pub mod analysis;
pub mod bag;
pub mod cli;
pub mod config;
pub mod model;
pub mod msgs;
pub mod ros;

//! The ROS 2 node `nosecap node`: a thin shell around the [`crate::model::Separation`] stepper,
//! built on ros2-client (RustDDS) and tokio.
//!
//! - [`args`]: the `--ros-args` command line as rcl reads it; [`params_file`]: params YAML and
//!   `-p` overrides as rcl gathers them; [`names`]: name expansion and remapping.
//! - [`params`]: the node's parameters and their rules.
//! - [`dds`]: the DDS participant from `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, ...
//! - [`qos`]: the QoS of every topic.
//! - [`log`]: console (rcutils format) and `/rosout` logging.
//! - [`introspection`]: `~/get_type_description` and [`introspection::serve`] for services.
//! - [`diagnostics`]: what `/diagnostics` reports.

pub mod action;
pub mod args;
pub mod dds;
pub mod diagnostics;
pub mod engine;
pub mod introspection;
pub mod log;
pub mod names;
pub mod node;
pub mod params;
pub mod params_file;
pub mod qos;
pub mod time;

pub use node::{run, NodeError, NodeSetup};

//! The ROS 2 node `nosecap node`: a thin shell around the [`crate::engine`], built on
//! ros2-client (RustDDS) and tokio. Owns what makes the engine a ROS 2 node and nothing of the
//! separation itself (the command rules, the topic table, the output order and the step schedule
//! are the engine's): the DDS wiring and recording, the node's loop and its pacing, the command
//! line, parameters, names, QoS in DDS form, logging, time, the action server, introspection
//! and diagnostics.
//!
//! - [`node`]: the node's DDS endpoints from the engine's topic table, its services, and
//!   recording; it feeds the [`driver`] and publishes what it emits.
//! - [`driver`]: the node's loop without DDS: the engine over a stream of inputs, a sink and a
//!   clock, with the three pacing strategies.
//! - [`time`]: the ROS clock (system time or `/clock`) and the wall-clock step schedule;
//!   [`timer`]: the precise timer real-time steps are waited for with.
//! - [`action`]: the `~/separate` action server, driving the same engine as the topics.
//! - [`args`]: the `--ros-args` command line as rcl reads it; [`params_file`]: params YAML and
//!   `-p` overrides as rcl gathers them; [`names`]: name expansion and remapping.
//! - [`params`]: the node's parameters and their rules; [`param_services`]: the six
//!   parameter services.
//! - [`lifecycle`]: the managed-node state machine and its services (`-p managed:=true`).
//! - [`service`]: how a service is served, in the request/reply mapping of each client's rmw.
//! - [`dds`]: the DDS participant from `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, ...
//! - [`qos`]: each topic's DDS profile as the endpoints take it (the QoS and its DDS form are
//!   the topic table's).
//! - [`log`]: console (rcutils format) and `/rosout` logging.
//! - [`introspection`]: `~/get_type_description` and [`introspection::serve`] for services.
//! - [`diagnostics`]: what `/diagnostics` reports.

pub mod action;
pub mod args;
pub mod dds;
pub mod diagnostics;
pub mod driver;
pub mod introspection;
pub mod lifecycle;
pub mod log;
pub mod names;
pub mod node;
pub mod param_services;
pub mod params;
pub mod params_file;
pub mod qos;
pub mod service;
pub mod time;
pub mod timer;

pub use node::{run, NodeError, NodeSetup};

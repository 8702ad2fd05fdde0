//! # nosecap
//!
//! The NASA MSFC NOSECAP model of the Space Shuttle SRB nose-cap separation, as a library, a CLI
//! and a ROS 2 Jazzy node.
//!
//! ## Layout
//! - [`model`]: the physics, pure and deterministic (no I/O, no async, no ROS types): vehicle
//!   data, aerodynamic tables, atmosphere, equations of motion, integrators, the drogue-pack
//!   envelope, and the one [`model::Separation`] stepper that every front end drives.
//! - [`msgs`]: the `nosecap_msgs` and standard ROS 2 message types, CDR, type hashes, and the
//!   mapping of the stepper's samples to the node's messages.
//! - [`config`]: reading and validating vehicle, case and DCAP files; NOSECAP's printout.
//! - [`engine`]: booster state and commands in, the node's messages out, in one order, with the
//!   node's topic table as data and the step schedule; no DDS, no clock, no I/O. The node,
//!   replay, the demo and `bag make` drive it.
//! - [`bag`]: the rosbag2 container (MCAP, sqlite3, metadata, recovery); it knows no node.
//! - [`ros`]: the ROS 2 node, a thin shell around the engine: DDS wiring, `--ros-args`,
//!   parameters, clocks, pacing, recording.
//! - [`analysis`]: sweeps, dispersions, reliability campaigns and plots.
//! - [`pipeline`]: from file to file over the engine and the bag container: scenario files,
//!   `bag make`, replay.
//! - [`cli`]: one file per subcommand: arguments in, the library's results printed.
//!
//! ## Layers
//! Data flows one way: inputs -> validated config -> stepper -> engine -> DDS/bag/plot. Each
//! module imports (`crate::<module>`) only the modules its line names; `.ci/module_cycles.py`
//! reads this graph and fails on any import outside it, and on a cycle.
//!
//! ```text
//! model    -> (nothing)
//! msgs     -> model
//! config   -> model, msgs
//! engine   -> model, msgs, config
//! bag      -> msgs
//! ros      -> engine, bag, msgs, config, model
//! analysis -> model, config, msgs, engine
//! pipeline -> engine, bag, config, msgs, model
//! cli      -> any
//! ```

pub mod analysis;
pub mod bag;
pub mod cli;
pub mod config;
pub mod engine;
pub mod model;
pub mod msgs;
pub mod pipeline;
pub mod ros;

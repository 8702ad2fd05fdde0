//! The integration tests, one binary: each module below was a test binary of its own; they
//! share `support` (the DDS rig, the node binary as a child process, fixtures, mutators).
//!
//! Tests that open DDS participants are `#[ignore = "needs a network namespace"]`: run them with
//! `cargo test --test it -- --include-ignored` inside a private network namespace (see README,
//! Tests; `.ci/test` does so), so that a test that cannot run here shows as ignored.

mod support;

mod alloc_free;
mod analysis_cli;
mod analysis_dispersion;
mod analysis_plot;
mod analysis_reliability;
mod analysis_search;
mod bag_compression;
mod bag_container;
mod bag_errors;
mod bag_fuzz;
mod bag_replay;
mod cli_simulate;
mod config_files;
mod engine;
mod fuzz_inputs;
mod hardening_faults;
mod hardening_physics;
#[cfg(feature = "security")]
mod hardening_security;
mod model_analytic;
mod model_check_reference;
mod model_contact;
mod model_envelope;
mod model_properties;
mod msgs_cdr;
mod msgs_drift;
mod msgs_hashes;
mod msgs_outputs;
mod node_cli;
mod node_cyclonedds;
mod node_dds;
mod node_demo;
mod node_fastdds;
mod node_graph;
mod node_lifecycle;
mod node_markers;
mod replay_live;
mod seed_fortran;
mod soak_node;

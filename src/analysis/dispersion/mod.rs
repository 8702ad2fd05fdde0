//! Monte Carlo dispersion: many runs of one case with its inputs drawn from stated
//! uncertainties, the probability of contact with its Clopper-Pearson interval, and the
//! order-statistics success statement.
//!
//! Reproducibility: every draw comes from the counter-based generator of [`super::rng`]
//! (Philox4x32-10 keyed by the seed, the counter naming the run, the parameter and the draw), so
//! a run's inputs depend on (seed, parameter, run index) alone: not on the number of threads, on
//! sharding, or on the other parameters, and no generator is seeded per run.
//!
//! Sharding: shard `i/n` (1-based) takes runs `[(i-1) N / n, i N / n)`; [`Tally`] holds only
//! quantities that merge exactly (counts, run lists, extremes with their run index), so merged
//! shards equal the unsharded campaign field for field.
//!
//! Cost: a run builds no case. Each thread of a campaign keeps one [`Runner`], whose case the
//! run's draws are written into ([`Applier`]: the vehicle's numbers in place, its outlines
//! moved in place, the tables shared), so a run costs its trajectory, its draws and a few
//! thousand instructions more, and allocates only its record.
//!
//! Every run's applied inputs are read back from the case actually run ([`Param::applied`])
//! and checked against the drawn values; a run that fails is written out as a case file (and
//! its vehicle file) that `nosecap simulate --case FILE` re-runs alone with the same result,
//! bit for bit.
//!
//! - [`spec`]: the spec file: which inputs are dispersed and how, and the confidences.
//! - [`draws`]: one input's draw for one run, from its counter-based stream.
//! - [`campaign`]: the runs of a campaign (or of a shard of one), on a rayon pool.
//! - [`tally`]: what a campaign found, in quantities that merge exactly, and the merge.
//! - [`case_file`]: a run written out as a case file that `nosecap simulate --case` re-runs.
//!
//! The shards themselves ([`crate::analysis::shard`]) are shared with the reliability campaigns.
//!
//! [`Applier`]: crate::analysis::params::Applier
//! [`Param::applied`]: crate::analysis::params::Param::applied

pub mod campaign;
pub mod case_file;
pub mod draws;
pub mod spec;
pub mod tally;

pub use campaign::{Campaign, Contacts, RunCase, RunRecord, Runner, APPLIED_TOLERANCE};
pub use case_file::{write_case_file, write_failed_case};
pub use draws::{draw, stream_id};
pub use spec::{Distribution, Spec, DEFAULT_SPEC};
pub use tally::{Extreme, Tally};

//! Many runs of the one model, and pictures of them: the answer to the report's design question,
//! "what velocity increment had to be imparted to the nose cap so that it would separate
//! without contacting the chute packs".
//!
//! - [`params`]: the case inputs a sweep varies or a dispersion draws, by name and unit.
//! - [`search`]: the minimum DV that clears the pack with a margin, by a checked bisection.
//! - [`sweep`]: a grid over case inputs, one minimum DV per grid point, in parallel.
//! - [`dispersion`]: Monte Carlo over stated input uncertainties, with seeded per-parameter
//!   streams, shards that merge, and the failed runs written out as case files.
//! - [`shard`]: a campaign's shards for a batch scheduler (Slurm, Kubernetes) and the check
//!   that merged parts cover the runs once.
//! - [`rng`]: the counter-based generator (Philox4x32-10) every draw comes from.
//! - [`reliability`]: p_contact against DV per condition and the smallest DV that meets a
//!   required reliability at a confidence.
//! - [`stats`]: the Clopper-Pearson interval and the order-statistics success statement.
//! - [`plot`]: the report's Figure 3, clearance versus time, the minimum-DV map, the
//!   dispersion scatter and the reliability curves, as SVG or PNG.
//! - [`trace`]: a run's samples, for the trajectory figure.
//! - [`markers_view`]: the node's markers as `config/nosecap.rviz` shows them, drawn from a bag.
//!
//! Every run here is [`crate::model::Case::run`] or the [`crate::model::Separation`] stepper:
//! nothing in this module knows an equation of motion.

pub mod dispersion;
pub mod markers_view;
pub mod params;
pub mod plot;
pub mod reliability;
pub mod rng;
pub mod search;
pub mod shard;
pub mod stats;
pub mod sweep;
pub mod trace;

use crate::model::ModelError;

/// What a sweep, a dispersion or a plot can refuse or fail with.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// Bad input: a name, a range, a spec file, an option value.
    #[error("{0}")]
    Input(String),
    /// The model refused a case or failed in a run.
    #[error("{context}: {source}")]
    Model {
        context: String,
        #[source]
        source: ModelError,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("plot {path}: {message}")]
    Plot { path: String, message: String },
    /// A check of the campaign's own bookkeeping failed (a value applied differs from the one
    /// drawn, shards that do not fit together).
    #[error("{0}")]
    Check(String),
}

impl AnalysisError {
    pub(crate) fn input(message: impl Into<String>) -> Self {
        AnalysisError::Input(message.into())
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        AnalysisError::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// Whether this is bad input (exit status 2 at the command line).
    pub fn is_input(&self) -> bool {
        matches!(self, AnalysisError::Input(_))
    }
}

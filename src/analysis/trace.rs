//! A run's samples, as the trajectory figure takes them: the initial sample and one a step.

use super::AnalysisError;
use crate::model::{Case, RunSummary, Sample};

/// Run a case with the stepper and collect what [`super::plot::trajectory_figure`] needs.
pub fn run_with_samples(case: &Case) -> Result<(Vec<Sample>, RunSummary), AnalysisError> {
    let model = |source| AnalysisError::Model {
        context: case.name.clone(),
        source,
    };
    let mut sep = case.start().map_err(model)?;
    let samples = sep
        .samples()
        .collect::<Result<Vec<_>, _>>()
        .map_err(model)?;
    Ok((samples, sep.summary()))
}

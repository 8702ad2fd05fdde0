//! The NOSECAP physics: pure, deterministic, no I/O, no async, no ROS types.
//!
//! - [`vehicle`]: mass properties, geometry, tracked points and the drogue-pack envelope.
//! - [`tables`] and [`aero`]: linear tables, the proximity aerodynamics (CN, CA, CM versus alpha
//!   and dX/D) and the internal-pressure table.
//! - [`atmosphere`]: US Standard Atmosphere 1976 density and inverse-square gravity.
//! - [`dynamics`]: the state, the report's equations of motion (section II.B) and initial conditions.
//! - [`integrator`]: `rk4` (full-state classical RK4) and `legacy` (NOSECAP's step).
//! - [`angles`]: the attitude's sine and cosine and the angle of attack inside a step, from their
//!   increments over the step's start.
//! - [`geometry`]: outlines (vertex-in-polygon, signed distance, convex parts and their bound).
//! - [`envelope`]: subroutine DIST's line and the pack outline.
//! - [`contact`]: the continuous contact check of the cap outline against the pack outline.
//! - [`roots`]: the root finders events are located with.
//! - [`units`]: British units to SI.
//! - [`separation`]: the [`Separation`] stepper every front end drives, and its batch runner.

pub mod aero;
pub mod angles;
pub mod atmosphere;
pub mod breakpoints;
pub mod contact;
pub mod dynamics;
pub mod envelope;
pub mod geometry;
pub mod integrator;
pub mod roots;
pub mod separation;
pub mod tables;
pub mod units;
pub mod vehicle;

pub use aero::{AeroMode, AeroTables};
pub use dynamics::{Conditions, State};
pub use integrator::Integrator;
pub use separation::{base_points_booster, booster_point, cap_outline_booster, mated_to_booster};
pub use separation::{
    Case, ClampCounts, ContactEvent, CrossingEvent, Outcome, RunOptions, RunSummary, Sample,
    Separation, StepResult,
};
pub use vehicle::Vehicle;

/// Everything the model can refuse. Messages name the field, the value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A scalar input broke its rule (finite, positive, within a range).
    #[error("{field} = {value}: {rule}")]
    InvalidValue {
        field: String,
        value: f64,
        rule: &'static str,
    },
    /// A table is malformed (lengths, ordering, non-finite entries).
    #[error("table {table}: {rule}")]
    InvalidTable { table: String, rule: String },
    /// The integration produced a non-finite state (it would otherwise publish NaN).
    #[error(
        "the state became non-finite at t = {elapsed_s} s ({what}); check the inputs \
         (a zero mass, inertia or density, or an extreme dynamic pressure)"
    )]
    NonFinite { elapsed_s: f64, what: &'static str },
}

impl ModelError {
    /// The error with the table named by `table` (for checks that name their table only when
    /// they fail).
    pub fn in_table(self, table: impl FnOnce() -> String) -> Self {
        match self {
            ModelError::InvalidTable { rule, .. } => ModelError::InvalidTable {
                table: table(),
                rule,
            },
            other => other,
        }
    }
}

/// Check that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::InvalidValue {
            field: field.to_string(),
            value,
            rule: "must be a finite number greater than zero",
        })
    }
}

/// Check that `value` is finite.
pub fn require_finite(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::InvalidValue {
            field: field.to_string(),
            value,
            rule: "must be a finite number",
        })
    }
}

/// Check that `value` is finite and within `[lo, hi]`.
pub fn require_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    rule: &'static str,
) -> Result<f64, ModelError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ModelError::InvalidValue {
            field: field.to_string(),
            value,
            rule,
        })
    }
}

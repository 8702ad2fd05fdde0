//! A grid over case inputs and, per grid point, the minimum DV that clears the pack.
//!
//! Axes are written `NAME=START:STOP:COUNT` (see [`super::params`] for the names): COUNT values
//! evenly from START to STOP, both included (COUNT = 1 gives START). Several axes make the
//! Cartesian product, the first axis varying slowest. Rows come out in grid order whatever the
//! number of threads: each grid point is an independent, deterministic computation.

use super::params::{self, Param, Quantity};
use super::search::{self, SearchOptions, SearchResult};
use super::AnalysisError;
use crate::model::Case;
use rayon::prelude::*;
use serde_json::{json, Map, Value};

/// Most grid points one sweep may have.
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub param: Param,
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

impl Axis {
    /// Parse `NAME=START:STOP:COUNT`.
    pub fn parse(text: &str) -> Result<Self, AnalysisError> {
        let bad = |why: &str| {
            AnalysisError::input(format!(
                "--vary '{text}': {why} (expected NAME=START:STOP:COUNT, e.g. \
                 angle_of_attack_deg=60:90:7)"
            ))
        };
        let (name, range) = text.split_once('=').ok_or_else(|| bad("no '='"))?;
        let param = Param::parse(name).map_err(|e| bad(&e.to_string()))?;
        if param.quantity == Quantity::DeltaV {
            return Err(bad(
                "DV is what the sweep solves for; set its bracket with --delta-v-range",
            ));
        }
        let parts: Vec<&str> = range.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("the range needs three fields"));
        }
        let num = |s: &str, what: &str| -> Result<f64, AnalysisError> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| bad(&format!("{what} '{s}' is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("{what} '{s}' is not finite")))
            }
        };
        let start = num(parts[0], "START")?;
        let stop = num(parts[1], "STOP")?;
        let count: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad(&format!("COUNT '{}' is not a whole number", parts[2])))?;
        if count == 0 {
            return Err(bad("COUNT must be at least 1"));
        }
        if count > MAX_GRID_POINTS {
            return Err(bad(&format!("COUNT must be at most {MAX_GRID_POINTS}")));
        }
        Ok(Self {
            param,
            start,
            stop,
            count,
        })
    }

    /// The axis values, in the name's unit.
    pub fn values(&self) -> Vec<f64> {
        if self.count == 1 {
            return vec![self.start];
        }
        let n = (self.count - 1) as f64;
        (0..self.count)
            .map(|i| {
                if i + 1 == self.count {
                    self.stop
                } else {
                    self.start + (self.stop - self.start) * i as f64 / n
                }
            })
            .collect()
    }
}

/// The grid points: one value per axis, first axis slowest. No axis: one point (the case).
pub fn grid(axes: &[Axis]) -> Result<Vec<Vec<f64>>, AnalysisError> {
    for (i, a) in axes.iter().enumerate() {
        if let Some(b) = axes[..i]
            .iter()
            .find(|b| b.param.quantity == a.param.quantity)
        {
            return Err(AnalysisError::input(format!(
                "--vary {} and --vary {} set the same input",
                b.param.name, a.param.name
            )));
        }
    }
    let total = axes
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.count))
        .filter(|&t| t <= MAX_GRID_POINTS)
        .ok_or_else(|| {
            AnalysisError::input(format!(
                "the grid has more than {MAX_GRID_POINTS} points: use fewer or coarser axes"
            ))
        })?;
    let values: Vec<Vec<f64>> = axes.iter().map(Axis::values).collect();
    let mut points = Vec::with_capacity(total);
    for mut k in 0..total {
        let mut point = vec![0.0; axes.len()];
        for j in (0..axes.len()).rev() {
            point[j] = values[j][k % axes[j].count];
            k /= axes[j].count;
        }
        points.push(point);
    }
    Ok(points)
}

/// One grid point's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The point's inputs, by the names of the axes, in their units.
    pub inputs: Vec<(String, f64)>,
    pub result: SearchResult,
}

/// A finished sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub case_name: String,
    /// The base case's aerodynamic mode (a `free_flight` axis overrides it per row).
    pub aero_mode: crate::model::AeroMode,
    pub integrator: crate::model::Integrator,
    pub axes: Vec<Axis>,
    pub options: SearchOptions,
    pub rows: Vec<SweepRow>,
}

/// Run the sweep on the current rayon pool. `on_point` is called once per finished grid
/// point (for a progress bar). Every grid point is applied and validated before any runs.
pub fn run(
    base: &Case,
    axes: &[Axis],
    opts: &SearchOptions,
    on_point: &(dyn Fn() + Sync),
) -> Result<Sweep, AnalysisError> {
    opts.validate()?;
    let points = grid(axes)?;
    let cases: Vec<Case> = points
        .iter()
        .map(|p| {
            let values: Vec<(Param, f64)> = axes
                .iter()
                .zip(p)
                .map(|(a, v)| (a.param.clone(), *v))
                .collect();
            params::apply(base, &values)
        })
        .collect::<Result<_, _>>()?;
    let rows = points
        .par_iter()
        .zip(cases.par_iter())
        .map(|(p, case)| {
            let result = search::min_delta_v(case, opts);
            on_point();
            SweepRow {
                inputs: axes
                    .iter()
                    .zip(p)
                    .map(|(a, v)| (a.param.name.clone(), *v))
                    .collect(),
                result,
            }
        })
        .collect();
    Ok(Sweep {
        case_name: base.name.clone(),
        aero_mode: base.options.aero_mode,
        integrator: base.options.integrator,
        axes: axes.to_vec(),
        options: *opts,
        rows,
    })
}

/// The CSV columns after the inputs.
pub const CSV_COLUMNS: [&str; 9] = [
    "min_delta_v",
    "status",
    "fails_below",
    "first_clear_delta_v",
    "min_clearance_at_min_delta_v",
    "transitions",
    "scan_spacing",
    "runs",
    "note",
];

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

impl Sweep {
    /// One CSV row per grid point: the inputs (named as given), then [`CSV_COLUMNS`]
    /// (DVs in m/s, clearance in m; an empty field where there is no value).
    pub fn to_csv(&self) -> Result<String, AnalysisError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let csv_err = |e: csv::Error| AnalysisError::Check(format!("writing CSV: {e}"));
        let mut header: Vec<String> = self.axes.iter().map(|a| a.param.name.clone()).collect();
        header.extend(CSV_COLUMNS.iter().map(|s| s.to_string()));
        w.write_record(&header).map_err(csv_err)?;
        for row in &self.rows {
            let r = &row.result;
            let mut rec: Vec<String> = row.inputs.iter().map(|(_, v)| v.to_string()).collect();
            rec.extend([
                opt(r.min_delta_v),
                r.status.as_str().to_string(),
                opt(r.fails_below),
                opt(r.first_clear_delta_v),
                opt(r.min_clearance_at_min_delta_v),
                r.transitions.len().to_string(),
                r.scan_spacing.to_string(),
                r.runs.to_string(),
                r.note.clone(),
            ]);
            w.write_record(&rec).map_err(csv_err)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| AnalysisError::Check(format!("writing CSV: {e}")))?;
        String::from_utf8(bytes).map_err(|e| AnalysisError::Check(format!("writing CSV: {e}")))
    }

    /// `{"case", "margin", "delta_v_range", "tolerance", "scan_points", "varied", "rows"}`;
    /// each row holds its inputs by name and the search result (`min_delta_v` m/s, ...).
    pub fn to_json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|row| {
                let mut m = Map::new();
                for (name, v) in &row.inputs {
                    m.insert(name.clone(), json!(v));
                }
                let r = &row.result;
                m.insert("min_delta_v".into(), json!(r.min_delta_v));
                m.insert("status".into(), json!(r.status));
                m.insert("fails_below".into(), json!(r.fails_below));
                m.insert("first_clear_delta_v".into(), json!(r.first_clear_delta_v));
                m.insert(
                    "min_clearance_at_min_delta_v".into(),
                    json!(r.min_clearance_at_min_delta_v),
                );
                m.insert("transitions".into(), json!(r.transitions));
                m.insert("scan_spacing".into(), json!(r.scan_spacing));
                m.insert("runs".into(), json!(r.runs));
                m.insert("note".into(), json!(r.note));
                Value::Object(m)
            })
            .collect();
        json!({
            "case": self.case_name,
            "aero_mode": self.aero_mode,
            "integrator": self.integrator,
            "margin": self.options.margin_m,
            "delta_v_range": [self.options.delta_v_lo_mps, self.options.delta_v_hi_mps],
            "tolerance": self.options.tolerance_mps,
            "scan_points": self.options.scan_points,
            "varied": self.axes.iter().map(|a| a.param.name.clone()).collect::<Vec<_>>(),
            "rows": rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_grid_is_row_major() {
        let a = Axis::parse("alpha_deg=60:90:4").unwrap();
        assert_eq!(a.values(), vec![60.0, 70.0, 80.0, 90.0]);
        let b = Axis::parse("free_flight=0:1:2").unwrap();
        let g = grid(&[a, b]).unwrap();
        assert_eq!(g.len(), 8);
        assert_eq!(g[0], vec![60.0, 0.0]);
        assert_eq!(g[1], vec![60.0, 1.0]);
        assert_eq!(g[7], vec![90.0, 1.0]);
        assert_eq!(grid(&[]).unwrap(), vec![Vec::<f64>::new()]);
        assert_eq!(
            Axis::parse("mass_kg=100:100:1").unwrap().values(),
            vec![100.0]
        );
    }

    #[test]
    fn bad_axes_say_why() {
        for (text, want) in [
            ("alpha_deg", "no '='"),
            ("alpha_deg=1:2", "three fields"),
            ("alpha_deg=1:x:3", "STOP 'x' is not a number"),
            ("alpha_deg=1:2:0", "at least 1"),
            ("alpha_deg=1:2:2.5", "whole number"),
            ("delta_v_mps=1:2:3", "--delta-v-range"),
            ("alpha=1:2:3", "alpha_deg"),
        ] {
            let e = Axis::parse(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
        let a = Axis::parse("alpha_deg=1:2:3").unwrap();
        let b = Axis::parse("angle_of_attack_rad=1:2:3").unwrap();
        assert!(grid(&[a, b])
            .unwrap_err()
            .to_string()
            .contains("same input"));
    }
}

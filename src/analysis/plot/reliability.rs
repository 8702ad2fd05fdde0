//! p_contact against DV with its Clopper-Pearson band and the requirement line, one curve per
//! condition.

use super::chart::*;
use super::fonts::text_available;
use super::{render, Figure};
use crate::analysis::reliability::Reliability;
use crate::analysis::AnalysisError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

struct ReliabilityFigure<'a> {
    result: &'a Reliability,
    title: String,
}

/// Draw p_contact against the nominal DV (log scale), one curve per condition with its
/// Clopper-Pearson band, the requirement 1 - R as a line and each condition's `min_delta_v`
/// marked. A point with no contact is drawn at the floor of the axis.
pub fn reliability_figure(result: &Reliability, path: &Path) -> Result<(), AnalysisError> {
    if result.rows.iter().all(|r| r.points.is_empty()) {
        return Err(AnalysisError::input(
            "a reliability figure needs campaign points",
        ));
    }
    let req = &result.requirement;
    let title = format!(
        "{} ({}): p_contact vs DV, {} runs per point; requirement {} at {} % ({})",
        result.case,
        mode_name(result.aero_mode),
        result.runs_per_point,
        req.reliability,
        crate::analysis::stats::percent(req.confidence),
        req.criterion.name()
    );
    render(&ReliabilityFigure { result, title }, path, text_available())
}

impl Figure for ReliabilityFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let r = self.result;
        let req = &r.requirement;
        let root = if text {
            root.titled(&self.title, ("sans-serif", 18)).map_err(s)?
        } else {
            root.margin(10, 0, 0, 0)
        };
        let limit = 1.0 - req.reliability;
        let floor = (0.2 * limit).min(0.2 / r.runs_per_point.max(1) as f64);
        let dvs: Vec<f64> = r
            .rows
            .iter()
            .flat_map(|row| row.points.iter().map(|p| p.delta_v_mps))
            .collect();
        let (x0, x1) = padded(
            dvs.iter().copied().fold(f64::INFINITY, f64::min),
            dvs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            0.03,
        );
        let names = (
            "nominal separation velocity increment DV, m/s".into(),
            format!(
                "p_contact ({} % Clopper-Pearson band; no contact at the floor)",
                crate::analysis::stats::percent(req.confidence)
            ),
        );
        let y = (floor..1.0).log_scale();
        let mut chart = framed(&root, 15, labels(text), x0..x1, y, text, names, true)?;
        let lifted = |v: f64| v.max(floor);
        let line = chart
            .draw_series(LineSeries::new(
                vec![(x0, limit), (x1, limit)],
                BLACK.stroke_width(2),
            ))
            .map_err(s)?;
        if text {
            line.label(format!("requirement 1 - R = {limit:.3e}"))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                });
        }
        let n = r.rows.len();
        for (i, row) in r.rows.iter().enumerate() {
            let colour = if n == 1 {
                CLEARED
            } else {
                ramp(i as f64 / (n - 1) as f64)
            };
            let bounds: Vec<(f64, (f64, f64))> = row
                .points
                .iter()
                .map(|p| {
                    let (lo, hi) =
                        crate::analysis::stats::clopper_pearson(p.contacts, p.runs, req.confidence);
                    (p.delta_v_mps, (lifted(lo), lifted(hi)))
                })
                .collect();
            let mut band: Vec<(f64, f64)> = bounds.iter().map(|(x, (_, hi))| (*x, *hi)).collect();
            band.extend(bounds.iter().rev().map(|(x, (lo, _))| (*x, *lo)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.18).filled(),
                )))
                .map_err(s)?;
            let curve: Vec<(f64, f64)> = row
                .points
                .iter()
                .map(|p| {
                    (
                        p.delta_v_mps,
                        lifted(p.contacts as f64 / p.runs.max(1) as f64),
                    )
                })
                .collect();
            let drawn = chart
                .draw_series(LineSeries::new(curve.clone(), colour.stroke_width(2)))
                .map_err(s)?;
            if text {
                let name = if row.condition.is_empty() {
                    "p_contact".to_string()
                } else {
                    row.condition
                        .iter()
                        .map(|(k, v)| format!("{k} = {v}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let name = match row.min_delta_v {
                    Some(dv) => format!("{name}: min DV {dv:.3} m/s"),
                    None => format!("{name}: not met"),
                };
                drawn.label(name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .draw_series(curve.iter().map(|p| Circle::new(*p, 3, colour.filled())))
                .map_err(s)?;
            if let Some(dv) = row.min_delta_v {
                chart
                    .draw_series(LineSeries::new(
                        vec![(dv, floor), (dv, 1.0)],
                        colour.mix(0.7).stroke_width(1),
                    ))
                    .map_err(s)?;
            }
        }
        if text {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

//! The report's Figure 3 (the cap base line P-Q and the cap outline at successive times relative
//! to the drogue-pack outline, in the booster frame) beside the clearance versus time.
//!
//! Frames: the booster frame of the model (REP-103: x along the booster axis toward the nose,
//! z perpendicular in the pitch plane, from the cap CG's mated position). Figure 3 draws z
//! across (along the cap base before separation, as the report's abscissa) and x up.

use super::chart::*;
use super::fonts::text_available;
use super::{render, Figure};
use crate::analysis::AnalysisError;
use crate::model::{base_points_booster, booster_point, cap_outline_booster};
use crate::model::{Case, RunSummary, Sample};
use nalgebra::Vector2;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One drawn instant of the cap, in the booster frame, as (z, x) pairs, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub elapsed_s: f64,
    /// Points P and Q (the base line).
    pub base: [(f64, f64); 2],
    /// The schematic outline: P, the nose shoulders, Q.
    pub outline: Vec<(f64, f64)>,
    /// The tracked thruster-post corner.
    pub corner: (f64, f64),
}

/// The data of the trajectory figure, in the booster frame as (z, x) pairs, m.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryData {
    pub title: String,
    /// The pack outline, closed.
    pub pack: Vec<(f64, f64)>,
    pub snapshots: Vec<Snapshot>,
    /// The corner's path at every step.
    pub corner_path: Vec<(f64, f64)>,
    /// (elapsed s, clearance m) while clearance is checked.
    pub clearance: Vec<(f64, f64)>,
    /// Margin line, m.
    pub margin_m: Option<f64>,
    /// Contact: elapsed s and the point (z, x).
    pub contact: Option<(f64, (f64, f64))>,
    /// (elapsed s, minimum clearance m).
    pub min_clearance: (f64, f64),
}

/// How many cap positions Figure 3 draws at most.
pub const SNAPSHOTS: usize = 9;

impl TrajectoryData {
    /// Build the figure's data from a run: `samples` are the initial sample and one per step
    /// (as the stepper yields them), `summary` the run's summary.
    pub fn new(
        case: &Case,
        samples: &[Sample],
        summary: &RunSummary,
        margin_m: Option<f64>,
    ) -> Result<Self, AnalysisError> {
        if samples.is_empty() {
            return Err(AnalysisError::input("a trajectory figure needs samples"));
        }
        let sep = case.start().map_err(|source| AnalysisError::Model {
            context: case.name.clone(),
            source,
        })?;
        let theta0 = sep.theta0_rad();
        let vehicle = &case.vehicle;
        // (z, x) of a booster-frame (x, z) point: the figure's axes.
        let zx = |p: Vector2<f64>| (p.y, p.x);
        let mut pack: Vec<(f64, f64)> =
            vehicle.pack_outline_booster().into_iter().map(zx).collect();
        pack.push(pack[0]);
        // The corner is the first tracked point (the CG without one).
        let corner_body = vehicle
            .data
            .tracked_points
            .first()
            .map(|p| Vector2::new(p.x1_m, p.z1_m))
            .unwrap_or_else(Vector2::zeros);
        let corner = |s: &Sample| zx(booster_point(theta0, s, corner_body));
        let n = samples.len();
        let stride = (n - 1).div_ceil(SNAPSHOTS - 1).max(1);
        let mut picks: Vec<usize> = (0..n).step_by(stride).collect();
        if picks.last() != Some(&(n - 1)) {
            picks.push(n - 1);
        }
        let snapshots = picks
            .iter()
            .map(|&i| {
                let s = &samples[i];
                Snapshot {
                    elapsed_s: s.elapsed_s,
                    base: base_points_booster(theta0, s).map(zx),
                    outline: cap_outline_booster(vehicle, theta0, s)
                        .into_iter()
                        .map(zx)
                        .collect(),
                    corner: corner(s),
                }
            })
            .collect();
        let corner_path = samples.iter().map(corner).collect();
        let clearance = samples
            .iter()
            .filter(|s| s.checking)
            .map(|s| (s.elapsed_s, s.clearance_m))
            .collect();
        let contact = summary
            .contact
            .map(|c| (c.elapsed_s, (c.point_booster.y, c.point_booster.x)));
        let outcome = match summary.outcome {
            crate::model::Outcome::Cleared => "cleared",
            crate::model::Outcome::Contact => "contact",
        };
        let title = format!(
            "{} ({}, {}): DV = {:.3} m/s, {} (minimum clearance {:.3} m)",
            case.name,
            mode_name(case.options.aero_mode),
            case.options.integrator.name(),
            case.conditions.delta_v_mps,
            outcome,
            summary.min_clearance_m
        );
        Ok(Self {
            title,
            pack,
            snapshots,
            corner_path,
            clearance,
            margin_m,
            contact,
            min_clearance: (summary.min_clearance_elapsed_s, summary.min_clearance_m),
        })
    }
}

impl Figure for TrajectoryData {
    fn size(&self) -> (u32, u32) {
        (1400, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let root = if text {
            root.titled(&self.title, ("sans-serif", 22)).map_err(s)?
        } else {
            root.margin(10, 0, 0, 0)
        };
        let (left, right) = root.split_horizontally(720);
        self.draw_geometry(&left, text)?;
        self.draw_clearance(&right, text)
    }
}

impl TrajectoryData {
    fn draw_geometry<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Drawn {
        let mut all: Vec<(f64, f64)> = self.pack.clone();
        for sn in &self.snapshots {
            all.extend(sn.outline.iter().copied());
            all.push(sn.corner);
        }
        let ((z0, z1), (x0, x1)) = bounds(&all);
        let (z0, z1) = padded(z0, z1, 0.05);
        let (x0, x1) = padded(x0, x1, 0.05);
        // Equal scales on both axes: widen the narrower range to the plot area's aspect.
        let label = if text { 55 } else { 8 };
        let (w, h) = area.dim_in_pixel();
        let pw = (w as f64 - label as f64 - 20.0).max(10.0);
        let ph = (h as f64 - label as f64 - 20.0).max(10.0);
        let (zs, xs) = (z1 - z0, x1 - x0);
        let scale = (zs / pw).max(xs / ph);
        let (zc, xc) = (0.5 * (z0 + z1), 0.5 * (x0 + x1));
        let (z0, z1) = (zc - 0.5 * scale * pw, zc + 0.5 * scale * pw);
        let (x0, x1) = (xc - 0.5 * scale * ph, xc + 0.5 * scale * ph);
        let names = (
            "z (booster frame), m".into(),
            "x (booster axis, toward the nose), m".into(),
        );
        let mut chart = framed(area, 10, label, z0..z1, x0..x1, text, names, true)?;
        chart
            .draw_series(std::iter::once(Polygon::new(
                self.pack.clone(),
                PACK_FILL.filled(),
            )))
            .map_err(s)?;
        let pack = chart
            .draw_series(LineSeries::new(
                self.pack.clone(),
                PACK_EDGE.stroke_width(2),
            ))
            .map_err(s)?;
        if text {
            pack.label("drogue pack outline").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], PACK_EDGE.stroke_width(2))
            });
        }
        let corner = chart
            .draw_series(LineSeries::new(
                self.corner_path.clone(),
                GREY.stroke_width(1),
            ))
            .map_err(s)?;
        if text {
            corner
                .label("thruster-post corner path")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREY));
        }
        let t_end = self
            .snapshots
            .last()
            .map(|s| s.elapsed_s)
            .unwrap_or(1.0)
            .max(1e-9);
        for (k, sn) in self.snapshots.iter().enumerate() {
            let c = ramp(sn.elapsed_s / t_end);
            let mut outline = sn.outline.clone();
            outline.push(outline[0]);
            let o = chart
                .draw_series(DashedLineSeries::new(
                    outline,
                    6,
                    4,
                    c.mix(0.8).stroke_width(1),
                ))
                .map_err(s)?;
            if text && k == 0 {
                o.label("cap outline (schematic)").legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1))
                });
            }
            let b = chart
                .draw_series(LineSeries::new(sn.base.to_vec(), c.stroke_width(3)))
                .map_err(s)?;
            if text && k == 0 {
                b.label("cap base P-Q").legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            }
            chart
                .draw_series(std::iter::once(Circle::new(sn.corner, 3, c.filled())))
                .map_err(s)?;
            if text {
                // Beside the base line's right-hand end, a few pixels off it.
                let end = if sn.base[0].0 > sn.base[1].0 {
                    sn.base[0]
                } else {
                    sn.base[1]
                };
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(end)
                            + Text::new(
                                format!("{:.3} s", sn.elapsed_s),
                                (6, -6),
                                ("sans-serif", 13).into_font().color(&c),
                            ),
                    ))
                    .map_err(s)?;
            }
        }
        if let Some((_, p)) = self.contact {
            let m = chart
                .draw_series(std::iter::once(Cross::new(p, 8, CONTACT.stroke_width(3))))
                .map_err(s)?;
            if text {
                m.label("contact")
                    .legend(|(x, y)| Cross::new((x + 10, y), 6, CONTACT.stroke_width(3)));
            }
        }
        if text {
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    }

    fn draw_clearance<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Drawn {
        let mut pts = self.clearance.clone();
        pts.push((0.0, 0.0));
        if let Some(m) = self.margin_m {
            pts.push((0.0, m));
        }
        let ((t0, t1), (c0, c1)) = bounds(&pts);
        let t1 = t1.max(self.snapshots.last().map(|s| s.elapsed_s).unwrap_or(t1));
        // Show the part near the pack: the curve leaves the top once the cap is well clear.
        let near = 0.4f64
            .max(3.0 * c0.abs())
            .max(2.0 * self.margin_m.unwrap_or(0.0).abs());
        let (c0, c1) = padded(c0, c1.min(near), 0.08);
        let names = (
            "elapsed time, s".into(),
            "clearance from the pack outline, m".into(),
        );
        let mut chart = framed(
            area,
            10,
            labels(text),
            t0.min(0.0)..t1,
            c0..c1,
            text,
            names,
            true,
        )?;
        chart
            .draw_series(LineSeries::new(vec![(t0.min(0.0), 0.0), (t1, 0.0)], BLACK))
            .map_err(s)?;
        if let Some(m) = self.margin_m {
            let l = chart
                .draw_series(DashedLineSeries::new(
                    vec![(t0.min(0.0), m), (t1, m)],
                    8,
                    5,
                    ORANGE.stroke_width(2),
                ))
                .map_err(s)?;
            if text {
                l.label(format!("margin {m} m")).legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], ORANGE.stroke_width(2))
                });
            }
        }
        let mut segments = clip_above(&self.clearance, c1).into_iter();
        let c = chart
            .draw_series(LineSeries::new(
                segments.next().unwrap_or_default(),
                CLEARED.stroke_width(2),
            ))
            .map_err(s)?;
        if text {
            c.label("clearance (signed: < 0 inside the pack)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], CLEARED.stroke_width(2))
                });
        }
        for seg in segments {
            chart
                .draw_series(LineSeries::new(seg, CLEARED.stroke_width(2)))
                .map_err(s)?;
        }
        let m = chart
            .draw_series(std::iter::once(Circle::new(
                self.min_clearance,
                5,
                CLEARED.filled(),
            )))
            .map_err(s)?;
        if text {
            m.label(format!(
                "minimum {:.4} m at {:.4} s",
                self.min_clearance.1, self.min_clearance.0
            ))
            .legend(|(x, y)| Circle::new((x + 10, y), 4, CLEARED.filled()));
        }
        if let Some((t, _)) = self.contact {
            let k = chart
                .draw_series(std::iter::once(Cross::new(
                    (t, 0.0),
                    8,
                    CONTACT.stroke_width(3),
                )))
                .map_err(s)?;
            if text {
                k.label(format!("contact at {t:.4} s"))
                    .legend(|(x, y)| Cross::new((x + 10, y), 6, CONTACT.stroke_width(3)));
            }
        }
        if text {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// Draw the report's Figure 3 (cap base P-Q and outline at successive times relative to the pack,
/// booster frame) beside the clearance versus time, to `path` (.svg or .png).
///
/// `samples`: the initial sample (`Separation::current()` before the first step) and then every
/// step's sample, as `simulate` collects them; `summary`: `Separation::summary()` at the end.
pub fn trajectory_figure(
    case: &Case,
    samples: &[Sample],
    summary: &RunSummary,
    path: &Path,
) -> Result<(), AnalysisError> {
    trajectory_figure_with_margin(case, samples, summary, None, path)
}

/// [`trajectory_figure`] with a clearance margin line.
pub fn trajectory_figure_with_margin(
    case: &Case,
    samples: &[Sample],
    summary: &RunSummary,
    margin_m: Option<f64>,
    path: &Path,
) -> Result<(), AnalysisError> {
    let data = TrajectoryData::new(case, samples, summary, margin_m)?;
    render(&data, path, text_available())
}

/// [`trajectory_figure`] drawn without any text (for machines without a font; tests).
pub fn trajectory_figure_text_free(
    case: &Case,
    samples: &[Sample],
    summary: &RunSummary,
    path: &Path,
) -> Result<(), AnalysisError> {
    let data = TrajectoryData::new(case, samples, summary, None)?;
    render(&data, path, false)
}

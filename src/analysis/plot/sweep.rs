//! The minimum DV over a sweep grid: a curve for one varied input, a family of curves or a
//! colour map for two.

use super::chart::*;
use super::fonts::text_available;
use super::{render, Figure};
use crate::analysis::sweep::Sweep;
use crate::analysis::AnalysisError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A second sweep axis with at most this many values is drawn as a family of curves.
pub const MAX_CURVES: usize = 5;

struct SweepFigure<'a> {
    sweep: &'a Sweep,
    title: String,
}

/// Draw the minimum DV over a sweep's grid to `path`: a curve against the varied input (one
/// axis; a single point with none); for two axes a family of curves (one per value of the
/// second axis, when it has at most [`MAX_CURVES`] values) or a colour map. Grid points
/// with no minimum DV are marked (red crosses, hatched grey cells), non-monotonic ones in
/// orange.
pub fn sweep_figure(sweep: &Sweep, path: &Path) -> Result<(), AnalysisError> {
    if sweep.axes.len() > 2 {
        return Err(AnalysisError::input(format!(
            "--plot draws one or two varied inputs; this sweep varies {}",
            sweep.axes.len()
        )));
    }
    let fig = SweepFigure {
        sweep,
        title: format!(
            "{} ({}, {}): minimum DV that clears the pack (margin {} m)",
            sweep.case_name,
            mode_name(sweep.aero_mode),
            sweep.integrator.name(),
            sweep.options.margin_m
        ),
    };
    render(&fig, path, text_available())
}

impl Figure for SweepFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let root = if text {
            root.titled(&self.title, ("sans-serif", 20)).map_err(s)?
        } else {
            root.margin(10, 0, 0, 0)
        };
        // Two axes: a colour map, unless the second is short enough for a family of curves.
        if self.sweep.axes.len() == 2 && self.sweep.axes[1].count > MAX_CURVES {
            self.draw_map(&root, text)
        } else {
            self.draw_curve(&root, text)
        }
    }
}

impl SweepFigure<'_> {
    fn draw_curve<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let sw = self.sweep;
        let xs: Vec<f64> = sw
            .rows
            .iter()
            .map(|r| r.inputs.first().map(|(_, v)| *v).unwrap_or(0.0))
            .collect();
        // One curve, or one per value of a second (short) axis.
        let groups: Vec<(Option<String>, Vec<usize>)> = match sw.axes.get(1) {
            Some(a) => a
                .values()
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    (
                        Some(format!("{} = {v}", a.param.name)),
                        (0..sw.rows.len()).filter(|k| k % a.count == j).collect(),
                    )
                })
                .collect(),
            None => vec![(None, (0..sw.rows.len()).collect())],
        };
        let mut pts: Vec<(f64, f64)> = sw
            .rows
            .iter()
            .zip(&xs)
            .filter_map(|(r, x)| r.result.min_delta_v.map(|y| (*x, y)))
            .collect();
        for (r, x) in sw.rows.iter().zip(&xs) {
            if r.result.min_delta_v.is_none() {
                let edge = match r.result.status {
                    crate::analysis::search::SearchStatus::LowEndClears => {
                        sw.options.delta_v_lo_mps
                    }
                    _ => sw.options.delta_v_hi_mps,
                };
                pts.push((*x, edge));
            }
        }
        pts.push((xs[0], 0.0));
        let ((x0, x1), (y0, y1)) = bounds(&pts);
        let (x0, x1) = padded(x0, x1, 0.05);
        let (y0, y1) = padded(y0, y1, 0.08);
        let xname = sw
            .axes
            .first()
            .map(|a| a.param.name.clone())
            .unwrap_or_else(|| "the case (no input varied)".into());
        let names = (xname, "minimum DV that clears, m/s".into());
        let mut chart = framed(area, 15, labels(text), x0..x1, y0..y1, text, names, true)?;
        let n = groups.len().max(2) - 1;
        for (g, (name, rows)) in groups.iter().enumerate() {
            let colour = if groups.len() == 1 {
                CLEARED
            } else {
                ramp(g as f64 / n as f64)
            };
            let found: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|&k| sw.rows[k].result.min_delta_v.map(|y| (xs[k], y)))
                .collect();
            let l = chart
                .draw_series(LineSeries::new(found.clone(), colour.stroke_width(2)))
                .map_err(s)?;
            if text {
                l.label(name.clone().unwrap_or_else(|| "minimum DV".into()))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .draw_series(found.iter().map(|p| Circle::new(*p, 4, colour.filled())))
                .map_err(s)?;
        }
        let odd: Vec<(f64, f64)> = sw
            .rows
            .iter()
            .zip(&xs)
            .filter(|(r, _)| r.result.status == crate::analysis::search::SearchStatus::NonMonotonic)
            .filter_map(|(r, x)| r.result.min_delta_v.map(|y| (*x, y)))
            .collect();
        if !odd.is_empty() {
            let o = chart
                .draw_series(
                    odd.iter()
                        .map(|p| TriangleMarker::new(*p, 8, ORANGE.stroke_width(2))),
                )
                .map_err(s)?;
            if text {
                o.label("outcome not monotonic in DV (see the row's note)")
                    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, ORANGE.stroke_width(2)));
            }
        }
        let missing: Vec<(f64, f64)> = sw
            .rows
            .iter()
            .zip(&xs)
            .filter(|(r, _)| r.result.min_delta_v.is_none())
            .map(|(r, x)| {
                let y = match r.result.status {
                    crate::analysis::search::SearchStatus::LowEndClears => {
                        sw.options.delta_v_lo_mps
                    }
                    _ => sw.options.delta_v_hi_mps,
                };
                (*x, y)
            })
            .collect();
        if !missing.is_empty() {
            let m = chart
                .draw_series(
                    missing
                        .iter()
                        .map(|p| Cross::new(*p, 7, CONTACT.stroke_width(2))),
                )
                .map_err(s)?;
            if text {
                m.label("no minimum in the bracket")
                    .legend(|(x, y)| Cross::new((x + 10, y), 6, CONTACT.stroke_width(2)));
            }
        }
        if text {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }

    fn draw_map<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let sw = self.sweep;
        let (ax, ay) = (&sw.axes[0], &sw.axes[1]);
        let (xv, yv) = (ax.values(), ay.values());
        let cell = |v: &[f64], i: usize| -> (f64, f64) {
            // Cell edges halfway to the neighbours (a unit cell for a single value).
            let w = if v.len() > 1 {
                (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
            } else {
                1.0
            };
            let w = if w == 0.0 { 1.0 } else { w };
            (v[i] - 0.5 * w, v[i] + 0.5 * w)
        };
        let (x0, _) = cell(&xv, 0);
        let (_, x1) = cell(&xv, xv.len() - 1);
        let (y0, _) = cell(&yv, 0);
        let (_, y1) = cell(&yv, yv.len() - 1);
        let vals: Vec<f64> = sw
            .rows
            .iter()
            .filter_map(|r| r.result.min_delta_v)
            .collect();
        let (vmin, vmax) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let (vmin, vmax) = if vmin.is_finite() {
            (vmin, vmax)
        } else {
            (0.0, 1.0)
        };
        let span = if vmax > vmin { vmax - vmin } else { 1.0 };
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(130));
        let label = labels(text);
        let names = (ax.param.name.clone(), ay.param.name.clone());
        let (xr, yr) = (x0.min(x1)..x0.max(x1), y0.min(y1)..y0.max(y1));
        let mut chart = framed(&main, 15, label, xr, yr, text, names, false)?;
        let show_values = text && xv.len() <= 12 && yv.len() <= 12;
        for (k, row) in sw.rows.iter().enumerate() {
            let (i, j) = (k / ay.count, k % ay.count);
            let (cx0, cx1) = cell(&xv, i);
            let (cy0, cy1) = cell(&yv, j);
            let r = &row.result;
            let style = match r.min_delta_v {
                Some(v) => ramp((v - vmin) / span).filled(),
                None => GREY.mix(0.35).filled(),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(cx0, cy0), (cx1, cy1)],
                    style,
                )))
                .map_err(s)?;
            let centre = (0.5 * (cx0 + cx1), 0.5 * (cy0 + cy1));
            if r.min_delta_v.is_none() {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        centre,
                        7,
                        CONTACT.stroke_width(2),
                    )))
                    .map_err(s)?;
            } else if r.status == crate::analysis::search::SearchStatus::NonMonotonic {
                chart
                    .draw_series(std::iter::once(TriangleMarker::new(
                        (cx0 + 0.15 * (cx1 - cx0), cy1 - 0.2 * (cy1 - cy0)),
                        6,
                        WHITE.filled(),
                    )))
                    .map_err(s)?;
            }
            if show_values {
                if let Some(v) = r.min_delta_v {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("{v:.2}"),
                            centre,
                            ("sans-serif", 13).into_font().color(&BLACK).pos(
                                plotters::style::text_anchor::Pos::new(
                                    plotters::style::text_anchor::HPos::Center,
                                    plotters::style::text_anchor::VPos::Center,
                                ),
                            ),
                        )))
                        .map_err(s)?;
                }
            }
        }
        // The colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(15)
            .margin_bottom(15 + label)
            .margin_right(10)
            .y_label_area_size(if text { 70 } else { 8 })
            .build_cartesian_2d(0.0..1.0, vmin..vmin + span)
            .map_err(s)?;
        let mut m = cb.configure_mesh();
        m.disable_mesh()
            .disable_x_axis()
            .y_label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14));
        if text {
            m.y_desc("minimum DV, m/s");
        } else {
            m.disable_y_axis();
        }
        m.draw().map_err(s)?;
        let steps = 64;
        cb.draw_series((0..steps).map(|k| {
            let a = vmin + span * k as f64 / steps as f64;
            let b = vmin + span * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                ramp(k as f64 / (steps - 1) as f64).filled(),
            )
        }))
        .map_err(s)?;
        Ok(())
    }
}

/// [`sweep_figure`] without text, for tests of the text-free path.
pub fn sweep_figure_text_free(sweep: &Sweep, path: &Path) -> Result<(), AnalysisError> {
    let fig = SweepFigure {
        sweep,
        title: String::new(),
    };
    render(&fig, path, false)
}

//! The dispersion scatter: minimum clearance against one drawn input, contact cases marked.

use super::chart::*;
use super::fonts::text_available;
use super::{render, Figure};
use crate::analysis::AnalysisError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One run of a dispersion, as the scatter draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScatterPoint {
    /// The drawn input on the horizontal axis, in its name's unit.
    pub x: f64,
    /// Minimum clearance of the run, m.
    pub min_clearance_m: f64,
    pub contact: bool,
}

struct ScatterFigure<'a> {
    points: &'a [ScatterPoint],
    x_name: &'a str,
    title: &'a str,
}

/// Draw the dispersion scatter (minimum clearance against the drawn `x_name`), contact cases as
/// red crosses, cleared ones as blue dots, with the zero-clearance line.
pub fn dispersion_figure(
    points: &[ScatterPoint],
    x_name: &str,
    title: &str,
    path: &Path,
) -> Result<(), AnalysisError> {
    if points.is_empty() {
        return Err(AnalysisError::input("a dispersion figure needs runs"));
    }
    render(
        &ScatterFigure {
            points,
            x_name,
            title,
        },
        path,
        text_available(),
    )
}

impl Figure for ScatterFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn {
        let root = if text {
            root.titled(self.title, ("sans-serif", 20)).map_err(s)?
        } else {
            root.margin(10, 0, 0, 0)
        };
        let mut pts: Vec<(f64, f64)> = self
            .points
            .iter()
            .map(|p| (p.x, p.min_clearance_m))
            .collect();
        pts.push((self.points[0].x, 0.0));
        let ((x0, x1), (y0, y1)) = bounds(&pts);
        let (x0, x1) = padded(x0, x1, 0.04);
        let (y0, y1) = padded(y0, y1, 0.06);
        let names = (
            format!("{} (drawn)", self.x_name),
            "minimum clearance over the run, m".into(),
        );
        let mut chart = framed(&root, 15, labels(text), x0..x1, y0..y1, text, names, true)?;
        chart
            .draw_series(LineSeries::new(vec![(x0, 0.0), (x1, 0.0)], BLACK))
            .map_err(s)?;
        let cleared: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| !p.contact)
            .map(|p| (p.x, p.min_clearance_m))
            .collect();
        let contact: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| p.contact)
            .map(|p| (p.x, p.min_clearance_m))
            .collect();
        let c = chart
            .draw_series(
                cleared
                    .iter()
                    .map(|p| Circle::new(*p, 2, CLEARED.mix(0.6).filled())),
            )
            .map_err(s)?;
        if text {
            c.label(format!("cleared ({})", cleared.len()))
                .legend(|(x, y)| Circle::new((x + 10, y), 3, CLEARED.filled()));
        }
        let k = chart
            .draw_series(
                contact
                    .iter()
                    .map(|p| Cross::new(*p, 4, CONTACT.stroke_width(2))),
            )
            .map_err(s)?;
        if text {
            k.label(format!("contact ({})", contact.len()))
                .legend(|(x, y)| Cross::new((x + 10, y), 4, CONTACT.stroke_width(2)));
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    }
}

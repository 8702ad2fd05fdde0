//! Figures, as SVG or PNG (chosen by the file extension), drawn with `plotters`:
//!
//! - [`trajectory_figure`]: the report's Figure 3 — the cap base line P-Q and the cap outline at
//!   successive times relative to the drogue-pack outline, in the booster frame — beside the
//!   clearance versus time.
//! - [`sweep_figure`]: the minimum DV over a sweep grid (a curve for one varied input, a map
//!   for two).
//! - [`dispersion_figure`]: the dispersion scatter, minimum clearance against one drawn input,
//!   contact cases marked.
//! - [`reliability_figure`]: p_contact against DV with its Clopper-Pearson band and the
//!   requirement line, one curve per condition.
//!
//! One file a figure ([`trajectory`], [`sweep`], [`dispersion`], [`reliability`]); what they
//! share is [`chart`] (the one chart set-up, `framed`, the legend, the palette) and, at the
//! edge, [`fonts`] (the font file that text needs, looked for once) and `render` (the file).
//! With no font at all the figures are still drawn, without any text (series, grid and frame
//! only), and a warning says so: a figure never fails for want of a font. The `_text_free`
//! variants draw without text whatever the machine has (tests of that path).
//!
//! Frames: the booster frame of the model (REP-103: x along the booster axis toward the nose,
//! z perpendicular in the pitch plane, from the cap CG's mated position). Figure 3 draws z
//! across (along the cap base before separation, as the report's abscissa) and x up.

pub mod chart;
pub mod dispersion;
pub mod fonts;
pub mod reliability;
pub mod sweep;
pub mod trajectory;

pub use chart::mode_name;
pub use dispersion::{dispersion_figure, ScatterPoint};
pub use fonts::{font, FONT_CANDIDATES};
pub use reliability::reliability_figure;
pub use sweep::{sweep_figure, sweep_figure_text_free, MAX_CURVES};
pub use trajectory::{
    trajectory_figure, trajectory_figure_text_free, trajectory_figure_with_margin, Snapshot,
    TrajectoryData, SNAPSHOTS,
};

use super::AnalysisError;
use chart::{s, Drawn};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The file formats a figure can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

/// The format named by a path's extension (`.svg` or `.png`, any case).
pub fn format_of(path: &Path) -> Result<Format, AnalysisError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(AnalysisError::input(format!(
            "{}: a figure is written as .svg or .png (the extension chooses)",
            path.display()
        ))),
    }
}

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn;
}

/// Draw `fig` into the file `path` (its extension the format), with text when `text`.
fn render<F: Figure>(fig: &F, path: &Path, text: bool) -> Result<(), AnalysisError> {
    let format = format_of(path)?;
    let err = |message: String| AnalysisError::Plot {
        path: path.display().to_string(),
        message,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(err(format!("the folder {} does not exist", dir.display())));
        }
    }
    let size = fig.size();
    match format {
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(s).map_err(err)?;
            fig.draw(&root, text).map_err(err)?;
            root.present().map_err(s).map_err(err)
        }
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(s).map_err(err)?;
            fig.draw(&root, text).map_err(err)?;
            root.present().map_err(s).map_err(err)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(format_of(Path::new("a.SVG")).unwrap(), Format::Svg);
        assert_eq!(format_of(Path::new("a/b.png")).unwrap(), Format::Png);
        let e = format_of(Path::new("a.pdf")).unwrap_err().to_string();
        assert!(e.contains(".svg or .png"), "{e}");
    }
}

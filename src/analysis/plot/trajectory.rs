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
//! Every chart is set up by one function (`framed`: margins, label areas, named axes or none).
//!
//! Text needs a TrueType font, read at run time: the file named by the `NOSECAP_FONT`
//! environment variable, else DejaVu Sans (Debian's and Ubuntu's `fonts-dejavu-core`, present
//! on the project's machines and installed by `.ci/run`), else Liberation Sans or a few other
//! system paths. With no font at all the figures are still drawn, without any text (series,
//! grid and frame only), and a warning says so: a figure never fails for want of a font.
//!
//! Frames: the booster frame of the model (REP-103: x along the booster axis toward the nose,
//! z perpendicular in the pitch plane, from the cap CG's mated position). Figure 3 draws z
//! across (along the cap base before separation, as the report's abscissa) and x up.

use crate::analysis::reliability::Reliability;
use crate::analysis::sweep::Sweep;
use crate::analysis::AnalysisError;
use crate::model::{base_points_booster, booster_point, cap_outline_booster};
use crate::model::{Case, RunSummary, Sample};
use nalgebra::Vector2;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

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

/// Font files tried, in order, after `NOSECAP_FONT`.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The font registered for figure text, if one was found (the path).
pub fn font() -> Option<&'static str> {
    static FONT: OnceLock<Option<String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let from_env = std::env::var("NOSECAP_FONT").ok().filter(|s| !s.is_empty());
        let candidates = from_env
            .iter()
            .map(String::as_str)
            .chain(FONT_CANDIDATES.iter().copied());
        for path in candidates {
            let Ok(bytes) = std::fs::read(path) else {
                continue;
            };
            // The font lives as long as the program (plotters keeps a 'static reference).
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return Some(path.to_string());
            }
        }
        tracing::warn!(
            "no font found (set NOSECAP_FONT to a .ttf file, or install fonts-dejavu-core): \
             figures are drawn without text"
        );
        None
    })
    .as_deref()
}

type Drawn = Result<(), String>;

/// The figures' legend box, in one style.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Drawn {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(s)
}

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Pixels for an axis' labels.
fn labels(text: bool) -> u32 {
    if text {
        60
    } else {
        8
    }
}

/// The figures' one chart set-up: a Cartesian chart on `area` with `label` pixels for each axis'
/// labels, the axes named by `names` (or, without text, no axes at all), the mesh drawn when
/// `grid`.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn framed<'a, DB, X, Y>(
    area: &'a DrawingArea<DB, Shift>,
    margin: u32,
    label: u32,
    x: X,
    y: Y,
    text: bool,
    names: (String, String),
    grid: bool,
) -> Result<ChartContext<'a, DB, Cartesian2d<X::CoordDescType, Y::CoordDescType>>, String>
where
    DB: DrawingBackend + 'a,
    X: AsRangedCoord,
    Y: AsRangedCoord,
    X::CoordDescType: ValueFormatter<X::Value>,
    Y::CoordDescType: ValueFormatter<Y::Value>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(margin)
        .x_label_area_size(label)
        .y_label_area_size(label)
        .build_cartesian_2d(x, y)
        .map_err(s)?;
    let mut mesh = chart.configure_mesh();
    if !grid {
        mesh.disable_mesh();
    }
    if text {
        mesh.x_desc(names.0).y_desc(names.1);
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw().map_err(s)?;
    Ok(chart)
}

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> Drawn;
}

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

/// Whether text can be drawn: a font was found.
fn text_available() -> bool {
    font().is_some()
}

const PACK_FILL: RGBColor = RGBColor(222, 226, 236);
const PACK_EDGE: RGBColor = RGBColor(60, 70, 100);
const CONTACT: RGBColor = RGBColor(200, 30, 30);
const CLEARED: RGBColor = RGBColor(40, 90, 200);
const GREY: RGBColor = RGBColor(120, 120, 120);
const ORANGE: RGBColor = RGBColor(230, 130, 20);

/// A colour along a blue - teal - yellow - orange ramp, `f` in 0..1.
fn ramp(f: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 4] = [
        (0.0, (40.0, 50.0, 150.0)),
        (0.4, (30.0, 140.0, 140.0)),
        (0.75, (200.0, 190.0, 40.0)),
        (1.0, (230.0, 110.0, 20.0)),
    ];
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut i = 0;
    while i + 2 < STOPS.len() && f > STOPS[i + 1].0 {
        i += 1;
    }
    let (f0, c0) = STOPS[i];
    let (f1, c1) = STOPS[i + 1];
    let t = ((f - f0) / (f1 - f0)).clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + t * (b - a)).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

/// How figures name the aerodynamic mode.
pub fn mode_name(mode: crate::model::AeroMode) -> &'static str {
    match mode {
        crate::model::AeroMode::Proximity => "afterbody present",
        crate::model::AeroMode::FreeFlight => "free flight, the sled",
    }
}

/// Range with a margin, never empty.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * frac
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

fn bounds<'a>(points: impl IntoIterator<Item = &'a (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let mut b = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            b.0 .0 = b.0 .0.min(x);
            b.0 .1 = b.0 .1.max(x);
            b.1 .0 = b.1 .0.min(y);
            b.1 .1 = b.1 .1.max(y);
        }
    }
    b
}

// ---------------------------------------------------------------------------------------------
// Figure 3 and clearance versus time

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

/// The parts of a polyline at or below `top`, each ending (or starting) where it crosses it.
fn clip_above(points: &[(f64, f64)], top: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        if i > 0 {
            let (px, py) = points[i - 1];
            if (py <= top) != (y <= top) {
                let f = (top - py) / (y - py);
                cur.push((px + f * (x - px), top));
                if y > top {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
        if y <= top {
            cur.push((x, y));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out.retain(|seg| !seg.is_empty());
    if out.is_empty() {
        out.push(Vec::new());
    }
    out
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

/// Run a case with the stepper and collect what [`trajectory_figure`] needs.
pub fn run_with_samples(case: &Case) -> Result<(Vec<Sample>, RunSummary), AnalysisError> {
    let model = |source| AnalysisError::Model {
        context: case.name.clone(),
        source,
    };
    let mut sep = case.start().map_err(model)?;
    let mut samples = vec![*sep.current()];
    while let Some(out) = sep.step().map_err(model)? {
        samples.push(out.sample);
    }
    Ok((samples, sep.summary()))
}

// ---------------------------------------------------------------------------------------------
// The minimum-DV map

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
                    crate::analysis::search::SearchStatus::LowEndClears => sw.options.delta_v_lo_mps,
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
                    crate::analysis::search::SearchStatus::LowEndClears => sw.options.delta_v_lo_mps,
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

// ---------------------------------------------------------------------------------------------
// The dispersion scatter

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

/// [`sweep_figure`] and [`dispersion_figure`] without text, for tests of the text-free path.
pub fn sweep_figure_text_free(sweep: &Sweep, path: &Path) -> Result<(), AnalysisError> {
    let fig = SweepFigure {
        sweep,
        title: String::new(),
    };
    render(&fig, path, false)
}

// ---------------------------------------------------------------------------------------------
// Reliability: p_contact against DV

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

    #[test]
    fn lines_are_clipped_at_the_top() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let segs = clip_above(&pts, 1.0);
        assert_eq!(segs.len(), 2);
        assert_eq!(segs[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(segs[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
    }

    #[test]
    fn ramp_runs_blue_to_orange() {
        assert_eq!(ramp(0.0), RGBColor(40, 50, 150));
        assert_eq!(ramp(1.0), RGBColor(230, 110, 20));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
    }
}

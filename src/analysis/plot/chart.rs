//! What every figure shares: the one chart set-up (`framed`: margins, label areas, named axes
//! or none), the legend box, the palette, axis ranges with a margin, lines clipped at the top
//! of a chart, and the name of the aerodynamic mode.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) type Drawn = Result<(), String>;

/// The figures' legend box, in one style.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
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

pub(super) fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Pixels for an axis' labels.
pub(super) fn labels(text: bool) -> u32 {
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
pub(super) fn framed<'a, DB, X, Y>(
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

pub(super) const PACK_FILL: RGBColor = RGBColor(222, 226, 236);
pub(super) const PACK_EDGE: RGBColor = RGBColor(60, 70, 100);
pub(super) const CONTACT: RGBColor = RGBColor(200, 30, 30);
pub(super) const CLEARED: RGBColor = RGBColor(40, 90, 200);
pub(super) const GREY: RGBColor = RGBColor(120, 120, 120);
pub(super) const ORANGE: RGBColor = RGBColor(230, 130, 20);

/// A colour along a blue - teal - yellow - orange ramp, `f` in 0..1.
pub(super) fn ramp(f: f64) -> RGBColor {
    pub(super) const STOPS: [(f64, (f64, f64, f64)); 4] = [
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
pub(super) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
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

pub(super) fn bounds<'a>(
    points: impl IntoIterator<Item = &'a (f64, f64)>,
) -> ((f64, f64), (f64, f64)) {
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

/// The parts of a polyline at or below `top`, each ending (or starting) where it crosses it.
pub(super) fn clip_above(points: &[(f64, f64)], top: f64) -> Vec<Vec<(f64, f64)>> {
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

#[cfg(test)]
mod tests {
    use super::*;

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

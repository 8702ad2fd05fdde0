//! One-dimensional tables with linear interpolation (NOSECAP's subroutine TBL), clamped at the
//! ends instead of leaving the output unset, with the clamp reported to the caller.

use super::ModelError;

/// Which end of a table an input fell off, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clamp {
    /// Inside the table.
    None,
    /// Below the first breakpoint: the first value was used.
    Below,
    /// Above the last breakpoint: the last value was used.
    Above,
}

/// Locate `x` in ascending `breakpoints`: the lower index and the fraction to the next one.
///
/// Exact at breakpoints (fraction 0 at `breakpoints[i]`), clamped outside the table.
#[inline(always)]
pub fn locate(breakpoints: &[f64], x: f64) -> (usize, f64, Clamp) {
    let n = breakpoints.len();
    if n < 2 || x <= breakpoints[0] {
        let clamp = if n > 0 && x < breakpoints[0] {
            Clamp::Below
        } else {
            Clamp::None
        };
        return (0, 0.0, clamp);
    }
    if x >= breakpoints[n - 1] {
        let clamp = if x > breakpoints[n - 1] {
            Clamp::Above
        } else {
            Clamp::None
        };
        return (n - 2, 1.0, clamp);
    }
    if x.is_nan() {
        // Not a location: NaN propagates to the caller, which reports the non-finite state.
        return (0, f64::NAN, Clamp::None);
    }
    // The last breakpoint at or below x (inside the table: 0 <= i <= n - 2).
    let i = breakpoints.partition_point(|&b| b <= x) - 1;
    let frac = (x - breakpoints[i]) / (breakpoints[i + 1] - breakpoints[i]);
    (i, frac, Clamp::None)
}

/// Ascending breakpoints with a constant-time [`locate`]: from the spacing alone when they are
/// evenly spaced (the aerodynamic alpha grid), else through a map from cells of the smallest
/// spacing to the interval each starts in, then at most a step or two to the exact interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    points: Vec<f64>,
    /// The first and last points (NaN for an empty grid).
    first: f64,
    last: f64,
    /// 1 / (points[i + 1] - points[i]) for each interval.
    inv_spacing: Vec<f64>,
    lookup: Lookup,
}

#[derive(Debug, Clone, PartialEq)]
enum Lookup {
    /// Evenly spaced, with 1 / spacing.
    Even(f64),
    /// Cells of width 1 / `inv_cell` from the first point; `interval[c]` is the interval that
    /// holds the start of cell `c`.
    Cells { inv_cell: f64, interval: Vec<u32> },
    /// Too many cells for the span (a very uneven table): binary search.
    Search,
}

/// Most cells a [`Grid`] maps before it falls back to a binary search.
const MAX_CELLS: f64 = 4096.0;

impl Grid {
    /// Points must be ascending (validated by the caller).
    pub fn new(points: Vec<f64>) -> Self {
        let n = points.len();
        let inv_spacing: Vec<f64> = points.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let lookup = if n < 3 {
            Lookup::Search
        } else {
            let span = points[n - 1] - points[0];
            let step = span / (n - 1) as f64;
            let tol = 1e-12 * points[n - 1].abs().max(points[0].abs()).max(1.0);
            let even = points
                .iter()
                .enumerate()
                .all(|(i, &p)| (p - (points[0] + i as f64 * step)).abs() <= tol);
            let smallest = points
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min);
            if even && step > 0.0 {
                Lookup::Even(1.0 / step)
            } else if smallest > 0.0 && span / smallest <= MAX_CELLS {
                let cells = (span / smallest).ceil() as usize + 1;
                let interval = (0..cells)
                    .map(|c| {
                        let start = points[0] + c as f64 * smallest;
                        let i = points.partition_point(|&p| p <= start).max(1) - 1;
                        i.min(n - 2) as u32
                    })
                    .collect();
                Lookup::Cells {
                    inv_cell: 1.0 / smallest,
                    interval,
                }
            } else {
                Lookup::Search
            }
        };
        Self {
            first: points.first().copied().unwrap_or(f64::NAN),
            last: points.last().copied().unwrap_or(f64::NAN),
            points,
            inv_spacing,
            lookup,
        }
    }

    /// The breakpoints.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// As [`locate`] on the points, without a search. Exact at breakpoints for an uneven grid;
    /// for an evenly spaced one the location comes from the spacing alone, and the fraction at a
    /// breakpoint is 0 or 1 to within rounding.
    #[inline(always)]
    pub fn locate(&self, x: f64) -> (usize, f64, Clamp) {
        let p = &self.points;
        let n = p.len();
        if !(x > self.first && x < self.last) {
            return locate(p, x);
        }
        // Inside the table, so n >= 2 and x - first lies in (0, last - first).
        let i = match &self.lookup {
            Lookup::Even(inv) => {
                let t = (x - self.first) * inv;
                let i = (t as u32 as usize).min(n - 2);
                return (i, t - i as f64, Clamp::None);
            }
            Lookup::Cells { inv_cell, interval } => {
                let c = (((x - self.first) * inv_cell) as u32 as usize).min(interval.len() - 1);
                // The cell's start lies in interval `i`; a cell is no wider than the narrowest
                // interval, so x is at most one breakpoint further on (or, by rounding at a
                // cell's edge, one back).
                let mut i = interval[c] as usize;
                if x >= p[i + 1] {
                    i += 1;
                } else if x < p[i] {
                    i -= 1;
                }
                i
            }
            Lookup::Search => p.partition_point(|&b| b <= x) - 1,
        };
        (i, (x - p[i]) * self.inv_spacing[i], Clamp::None)
    }
}

/// Interpolate `values` at a location from [`locate`].
#[inline(always)]
pub fn interpolate(values: &[f64], index: usize, frac: f64) -> f64 {
    if values.len() < 2 {
        return values.first().copied().unwrap_or(0.0);
    }
    if frac == 0.0 {
        values[index]
    } else if frac == 1.0 {
        values[index + 1]
    } else {
        values[index] + frac * (values[index + 1] - values[index])
    }
}

/// Validate a table: at least two points (or exactly one for `allow_single`), equal lengths,
/// finite entries, strictly ascending breakpoints.
pub fn validate(
    name: &str,
    breakpoints: &[f64],
    values: &[f64],
    allow_single: bool,
) -> Result<(), ModelError> {
    let bad = |rule: String| ModelError::InvalidTable {
        table: name.to_string(),
        rule,
    };
    let min = if allow_single { 1 } else { 2 };
    if breakpoints.len() < min {
        return Err(bad(format!(
            "needs at least {min} breakpoints, has {}",
            breakpoints.len()
        )));
    }
    if breakpoints.len() != values.len() {
        return Err(bad(format!(
            "{} breakpoints but {} values: the lengths must be equal",
            breakpoints.len(),
            values.len()
        )));
    }
    for (i, (&x, &y)) in breakpoints.iter().zip(values).enumerate() {
        if !x.is_finite() || !y.is_finite() {
            return Err(bad(format!(
                "entry {i} ({x}, {y}) is not finite: every entry must be a finite number"
            )));
        }
    }
    for (i, pair) in breakpoints.windows(2).enumerate() {
        if pair[1] <= pair[0] {
            return Err(bad(format!(
                "breakpoints must be strictly ascending, but entry {} ({}) follows {}",
                i + 1,
                pair[1],
                pair[0]
            )));
        }
    }
    Ok(())
}

/// A table y(x) with linear interpolation, clamped at the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Grid,
    y: Vec<f64>,
}

impl Table1 {
    /// Build and validate.
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self, ModelError> {
        validate(name, &x, &y, true)?;
        Ok(Self { x: Grid::new(x), y })
    }

    /// A table that is zero everywhere.
    pub fn zero() -> Self {
        Self {
            x: Grid::new(vec![0.0]),
            y: vec![0.0],
        }
    }

    /// The breakpoints.
    pub fn x(&self) -> &[f64] {
        self.x.points()
    }

    /// The values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Whether every value is zero.
    pub fn is_zero(&self) -> bool {
        self.y.iter().all(|&v| v == 0.0)
    }

    /// y at x, and whether x fell off the table.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> (f64, Clamp) {
        let (i, f, c) = self.x.locate(x);
        (interpolate(&self.y, i, f), c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_at_breakpoints_and_linear_between() {
        let t = Table1::new("t", vec![0.0, 1.0, 3.0], vec![2.0, 4.0, -2.0]).unwrap();
        assert_eq!(t.eval(0.0), (2.0, Clamp::None));
        assert_eq!(t.eval(1.0), (4.0, Clamp::None));
        assert_eq!(t.eval(3.0), (-2.0, Clamp::None));
        assert_eq!(t.eval(0.25).0, 2.5);
        assert_eq!(t.eval(2.0).0, 1.0);
        assert_eq!(t.eval(-1.0), (2.0, Clamp::Below));
        assert_eq!(t.eval(9.0), (-2.0, Clamp::Above));
        // NaN is not a location: it propagates, it does not panic.
        assert!(t.eval(f64::NAN).0.is_nan());
        assert!(Grid::new(vec![0.0, 0.1, 0.5]).locate(f64::NAN).1.is_nan());
    }

    #[test]
    fn grids_locate_as_the_search_does() {
        let uneven = vec![0.0, 0.05, 0.1, 0.2, 0.5, 1.0];
        let pressure = vec![0.0, 0.127, 0.254, 0.381, 1.27, 7.62];
        let wide = vec![0.0, 1e-6, 1.0];
        for points in [uneven, pressure, wide] {
            let grid = Grid::new(points.clone());
            let (lo, hi) = (points[0], points[points.len() - 1]);
            let mut xs: Vec<f64> = (0..=2000)
                .map(|k| lo - 0.1 + (hi - lo + 0.2) * k as f64 / 2000.0)
                .collect();
            xs.extend(&points);
            for &p in &points {
                // One and two ulps either side of every breakpoint.
                let bits = p.to_bits() as i64;
                for d in [-2i64, -1, 1, 2] {
                    if p != 0.0 {
                        xs.push(f64::from_bits((bits + d) as u64));
                    }
                }
            }
            for x in xs {
                let (i, f, c) = locate(&points, x);
                let (gi, gf, gc) = grid.locate(x);
                assert_eq!((gi, gc), (i, c), "x = {x} in {points:?}");
                assert!((gf - f).abs() <= 1e-14, "x = {x}: {gf} vs {f}");
                if points.contains(&x) && x > lo && x < hi {
                    assert_eq!(gf, 0.0, "exact at breakpoint {x}");
                }
            }
        }
    }

    #[test]
    fn validation_names_the_rule() {
        let e = Table1::new("dpr", vec![0.0, 2.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("strictly ascending"), "{e}");
        let e = Table1::new("dpr", vec![0.0, 1.0], vec![0.0]).unwrap_err();
        assert!(e.to_string().contains("lengths must be equal"), "{e}");
        let e = Table1::new("dpr", vec![0.0, f64::NAN], vec![0.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
    }
}

//! One-dimensional tables with linear interpolation (the seed's subroutine TBL), clamped at the
//! ends instead of leaving the output unset, with the clamp reported to the caller.

use super::ModelError;
use serde::{Deserialize, Serialize};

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
#[inline]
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
    // Tables here are short (at most a few dozen points): a linear scan beats a binary search.
    let mut i = 0;
    while breakpoints[i + 1] <= x {
        i += 1;
    }
    let frac = (x - breakpoints[i]) / (breakpoints[i + 1] - breakpoints[i]);
    (i, frac, Clamp::None)
}

/// Breakpoints with a constant-time [`locate`] when they are evenly spaced (the aerodynamic
/// alpha grid), and the same results as [`locate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    points: Vec<f64>,
    /// 1 / spacing, for evenly spaced points.
    inv_step: Option<f64>,
}

impl Grid {
    /// Points must be ascending (validated by the caller).
    pub fn new(points: Vec<f64>) -> Self {
        let n = points.len();
        let inv_step = (n >= 3)
            .then(|| {
                let step = (points[n - 1] - points[0]) / (n - 1) as f64;
                let tol = 1e-12 * points[n - 1].abs().max(points[0].abs()).max(1.0);
                let even = points
                    .iter()
                    .enumerate()
                    .all(|(i, &p)| (p - (points[0] + i as f64 * step)).abs() <= tol);
                (even && step > 0.0).then_some(1.0 / step)
            })
            .flatten();
        Self { points, inv_step }
    }

    /// As [`locate`] on the points.
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, f64, Clamp) {
        let p = &self.points;
        let n = p.len();
        if let Some(inv) = self.inv_step {
            if x > p[0] && x < p[n - 1] {
                // The index from the spacing, corrected by one where rounding put it off.
                let mut i = (((x - p[0]) * inv) as usize).min(n - 2);
                if x < p[i] {
                    i -= 1;
                } else if x >= p[i + 1] {
                    i += 1;
                }
                return (i, (x - p[i]) / (p[i + 1] - p[i]), Clamp::None);
            }
        }
        locate(p, x)
    }
}

/// Interpolate `values` at a location from [`locate`].
#[inline]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1 {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Table1 {
    /// Build and validate.
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self, ModelError> {
        validate(name, &x, &y, true)?;
        Ok(Self { x, y })
    }

    /// A table that is zero everywhere.
    pub fn zero() -> Self {
        Self {
            x: vec![0.0],
            y: vec![0.0],
        }
    }

    /// Whether every value is zero.
    pub fn is_zero(&self) -> bool {
        self.y.iter().all(|&v| v == 0.0)
    }

    /// y at x, and whether x fell off the table.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, Clamp) {
        let (i, f, c) = locate(&self.x, x);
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

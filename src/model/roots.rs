//! Root finders on a bracket: Newton's method from the cubic Hermite model of a step
//! ([`newton_root`]) with the Illinois variant of regula falsi ([`illinois`]) as its fallback.
//! The envelope crossing and the contact are located with them. Beside them the numerics the
//! contact search runs on: the cubic [`Hermite`] curve of a step (the integrator's dense output)
//! and the golden-section minimum ([`golden_min`]).

use nalgebra::Vector2;

/// Largest last Newton correction, as a fraction of the step, applied to the evaluated point by
/// first-order extrapolation instead of another evaluation: the extrapolation's error, of the
/// order of the correction squared over the time scale of the motion, is then far below the
/// root-finding tolerance.
pub const EXTRAPOLATED_CORRECTION: f64 = 1e-7;

/// A root found by [`newton_root`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root<T> {
    /// Where g vanishes, within the tolerance.
    pub tau: f64,
    /// The data of the point evaluated last, and the time from it to `tau` (zero when that point
    /// is the root; at most [`EXTRAPOLATED_CORRECTION`] steps otherwise). `None` when the root
    /// was not an evaluated point's neighbour (an end of the bracket, or Illinois's finish).
    pub last: Option<(T, f64)>,
}

/// A root of g on [0, h], given g and its rate at both ends (of opposite signs, or one zero),
/// to within `tol`. `eval(tau)` returns g, its rate (if defined) and data kept for the caller.
///
/// Newton's method from the root of the cubic Hermite model of g, kept inside the bracket; where
/// a Newton step would leave it, or a rate is undefined, [`illinois`] finishes on the bracket.
pub fn newton_root<T>(
    h: f64,
    (g0, rate0): (f64, Option<f64>),
    (g1, rate1): (f64, Option<f64>),
    tol: f64,
    eval: impl Fn(f64) -> (f64, Option<f64>, T),
) -> Root<T> {
    let root = |tau: f64, last: Option<(T, f64)>| Root { tau, last };
    if g0 == 0.0 {
        return root(0.0, None);
    }
    if g1 == 0.0 {
        return root(h, None);
    }
    let (mut a, mut ga, mut b, mut gb) = (0.0, g0, h, g1);
    let mut tau = match (rate0, rate1) {
        (Some(r0), Some(r1)) => hermite_root(g0, r0 * h, g1, r1 * h) * h,
        _ => g0 / (g0 - g1) * h,
    };
    for _ in 0..8 {
        let (g, rate, data) = eval(tau);
        if g == 0.0 {
            return root(tau, Some((data, 0.0)));
        }
        if (g > 0.0) == (ga > 0.0) {
            (a, ga) = (tau, g);
        } else {
            (b, gb) = (tau, g);
        }
        let step = rate.map(|r| -g / r).filter(|s| s.is_finite());
        let inside = |s: f64| tau + s > a.min(b) && tau + s < a.max(b);
        match step {
            // The correction is below the tolerance: this point is the root.
            Some(s) if s.abs() < tol => return root(tau, Some((data, 0.0))),
            Some(s) if s.abs() < EXTRAPOLATED_CORRECTION * h && inside(s) => {
                return root(tau + s, Some((data, s)))
            }
            Some(s) if inside(s) => tau += s,
            _ => break,
        }
    }
    let g = |tau: f64| eval(tau).0;
    root(illinois(g, a, b, ga, gb, tol), None)
}

/// The root in [0, 1] of the cubic Hermite polynomial with values `p0`, `p1` and slopes `m0`,
/// `m1` at 0 and 1 (p0, p1 of opposite signs); the linear root where Newton's method on the
/// cubic does not settle inside.
fn hermite_root(p0: f64, m0: f64, p1: f64, m1: f64) -> f64 {
    let linear = p0 / (p0 - p1);
    let mut s = linear;
    for _ in 0..6 {
        let (s2, s3) = (s * s, s * s * s);
        let p = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * m0
            + (3.0 * s2 - 2.0 * s3) * p1
            + (s3 - s2) * m1;
        let dp = (6.0 * s2 - 6.0 * s) * (p0 - p1)
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (3.0 * s2 - 2.0 * s) * m1;
        let next = s - p / dp;
        if !(next > 0.0 && next < 1.0) {
            return linear;
        }
        let settled = (next - s).abs() < 1e-15;
        s = next;
        if settled {
            break;
        }
    }
    s
}

/// The Illinois variant of regula falsi: a bracketed root of `f` on [a, b] with f(a) = fa and
/// f(b) = fb of opposite signs (or one zero), to within `tol` of it. Superlinear, never leaves
/// the bracket.
pub fn illinois(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut side = 0i8;
    let mut c = b;
    let mut last_evaluated = f64::NAN;
    for _ in 0..100 {
        c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        // Converged when the estimate moves by less than the tolerance (it is returned without
        // another evaluation) or the bracket is narrower than it.
        if (c - last_evaluated).abs() < tol {
            return c;
        }
        let fc = f(c);
        last_evaluated = c;
        if fc == 0.0 || (b - a).abs() < tol {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    c
}

/// The cubic Hermite curve through `p0`, `p1` with end derivatives `m0`, `m1` (per unit of
/// the step's fraction s in [0, 1]).
#[derive(Debug, Clone, Copy)]
pub struct Hermite {
    pub p0: Vector2<f64>,
    pub m0: Vector2<f64>,
    pub p1: Vector2<f64>,
    pub m1: Vector2<f64>,
}

impl Hermite {
    pub fn new(p0: Vector2<f64>, m0: Vector2<f64>, p1: Vector2<f64>, m1: Vector2<f64>) -> Self {
        Self { p0, m0, p1, m1 }
    }

    /// The same cubic on `[a, b]` (fractions), as a curve of its own over [0, 1].
    pub fn part(&self, a: f64, b: f64) -> Self {
        let w = b - a;
        Self::new(
            self.at(a),
            self.velocity(a) * w,
            self.at(b),
            self.velocity(b) * w,
        )
    }

    #[inline]
    pub fn at(&self, s: f64) -> Vector2<f64> {
        let (s2, s3) = (s * s, s * s * s);
        self.p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + self.m0 * (s3 - 2.0 * s2 + s)
            + self.p1 * (3.0 * s2 - 2.0 * s3)
            + self.m1 * (s3 - s2)
    }

    /// The most the curve strays from the chord of any part of it, as a fraction `f` of the
    /// step: `f^2` times this. Its second derivative is linear in s, so the larger of its end
    /// values bounds it, and a curve strays from a chord by at most 1/8 of that bound.
    pub fn sag(&self) -> f64 {
        let d = (self.p1 - self.p0) * 6.0;
        let at0 = d - self.m0 * 4.0 - self.m1 * 2.0;
        let at1 = -d + self.m0 * 2.0 + self.m1 * 4.0;
        // The larger norm (the square root is monotone and correctly rounded: the same value).
        at0.norm_squared().max(at1.norm_squared()).sqrt() / 8.0
    }

    /// d/ds.
    pub fn velocity(&self, s: f64) -> Vector2<f64> {
        let s2 = s * s;
        (self.p0 - self.p1) * (6.0 * s2 - 6.0 * s)
            + self.m0 * (3.0 * s2 - 4.0 * s + 1.0)
            + self.m1 * (3.0 * s2 - 2.0 * s)
    }
}

/// The minimum of `g` on [a, b] by golden section (assumes one minimum there; its ends count),
/// given the ends with their values `g(a)`, `g(b)`.
pub fn golden_min(g: &impl Fn(f64) -> f64, (a, ga): (f64, f64), (b, gb): (f64, f64)) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_9;
    let ends = [(a, ga), (b, gb)];
    let (mut a, mut b) = (a, b);
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut gc, mut gd) = (g(c), g(d));
    for _ in 0..30 {
        if gc < gd {
            b = d;
            d = c;
            gd = gc;
            c = b - R * (b - a);
            gc = g(c);
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + R * (b - a);
            gd = g(d);
        }
    }
    let inner = if gc < gd { (c, gc) } else { (d, gd) };
    ends.into_iter()
        .fold(inner, |m, x| if x.1 < m.1 { x } else { m })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_root_converges_from_the_hermite_model() {
        // g(t) = cos(t) - 0.5 on [0, 2]: root at pi/3, rate -sin(t).
        let g = |t: f64| (t.cos() - 0.5, Some(-t.sin()), t);
        let evaluations = std::cell::Cell::new(0);
        let eval = |t: f64| {
            evaluations.set(evaluations.get() + 1);
            g(t)
        };
        let end = (2f64.cos() - 0.5, Some(-2f64.sin()));
        let root = newton_root(2.0, (0.5, Some(0.0)), end, 1e-14, eval);
        assert!(
            (root.tau - std::f64::consts::FRAC_PI_3).abs() < 1e-14,
            "{root:?}"
        );
        let (evaluated, offset) = root.last.unwrap();
        assert_eq!(evaluated + offset, root.tau);
        assert!(offset.abs() <= EXTRAPOLATED_CORRECTION * 2.0);
        assert!(evaluations.get() <= 4, "{} evaluations", evaluations.get());
        // Without rates it still converges (regula falsi start, Illinois finish).
        let root = newton_root(2.0, (0.5, None), (2f64.cos() - 0.5, None), 1e-14, |t| {
            (t.cos() - 0.5, None, ())
        });
        assert!(
            (root.tau - std::f64::consts::FRAC_PI_3).abs() < 1e-13,
            "{root:?}"
        );
    }

    #[test]
    fn illinois_finds_roots_inside_the_bracket() {
        let r = illinois(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-15);
        assert!((r - 2f64.sqrt()).abs() < 1e-12, "{r}");
        let r = illinois(|x| (x - 0.3f64).powi(3), 0.0, 1.0, -0.027, 0.343, 1e-15);
        assert!((r - 0.3).abs() < 1e-4, "{r}");
    }
}

//! Sines, cosines and directions close to a known angle.
//!
//! Every Runge-Kutta stage evaluates sin and cos of the attitude and the angle of attack
//! atan2(W1, U1) at a state that differs from the step's start by a fraction of a step. Those
//! angles are a small increment away from values already known at the start, so they are
//! evaluated from the angle-addition formulas with a short series for the increment
//! (sin, cos to the d^7, d^8 terms; atan to the t^7 term), at a fraction of the cost of the
//! library functions and to within a couple of units in the last place of them. Beyond the
//! range where the series' remainder stays below half an ulp the library functions are used.

/// Largest attitude increment (rad) evaluated from the series: the first omitted term, d^9 / 9!,
/// is below 5e-17 there.
pub const NEAR: f64 = 0.0625;

/// Largest tangent of an angle-of-attack increment evaluated from the series: the first omitted
/// term, t^9 / 9, is below 1e-17 there.
pub const NEAR_ALPHA: f64 = 1.0 / 64.0;

/// Largest |reference angle of attack| (rad) used for an increment: away from +-pi, where
/// atan2 wraps around.
const WRAP_GUARD_RAD: f64 = 3.0;

/// An attitude and a velocity direction whose sine, cosine and angle are known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Attitude theta, rad, and its (sin, cos).
    pub theta_rad: f64,
    pub theta_sin_cos: (f64, f64),
    /// Body velocity (U1, W1), m/s, and its angle atan2(W1, U1), rad.
    pub u1_mps: f64,
    pub w1_mps: f64,
    pub alpha_rad: f64,
}

impl Reference {
    /// (sin, cos) of `theta`.
    #[inline(always)]
    pub fn sin_cos(&self, theta: f64) -> (f64, f64) {
        let d = theta - self.theta_rad;
        if d.is_nan() || d.abs() > NEAR {
            return theta.sin_cos();
        }
        let d2 = d * d;
        let sin_d = d + d * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0)));
        let cos_d_minus_1 =
            d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40320.0))));
        let (s0, c0) = self.theta_sin_cos;
        (
            s0 + (s0 * cos_d_minus_1 + c0 * sin_d),
            c0 + (c0 * cos_d_minus_1 - s0 * sin_d),
        )
    }

    /// atan2(w1, u1), rad.
    #[inline(always)]
    pub fn alpha(&self, u1: f64, w1: f64) -> f64 {
        let (ur, wr) = (self.u1_mps, self.w1_mps);
        // |v_ref| |v| sin and cos of the angle from the reference direction to (u1, w1).
        let cross = ur * w1 - wr * u1;
        let dot = ur * u1 + wr * w1;
        if !(dot > 0.0 && cross.abs() <= NEAR_ALPHA * dot && self.alpha_rad.abs() <= WRAP_GUARD_RAD)
        {
            return w1.atan2(u1);
        }
        let t = cross / dot;
        let t2 = t * t;
        let t4 = t2 * t2;
        // atan t = t - t^3/3 + t^5/5 - t^7/7 (Estrin's scheme: a shorter dependency chain).
        let q = (-1.0 / 3.0 + t2 * (1.0 / 5.0)) + t4 * (-1.0 / 7.0);
        let atan_t = t + (t * t2) * q;
        self.alpha_rad + atan_t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(theta: f64, alpha: f64, speed: f64) -> Reference {
        Reference {
            theta_rad: theta,
            theta_sin_cos: theta.sin_cos(),
            u1_mps: speed * alpha.cos(),
            w1_mps: speed * alpha.sin(),
            alpha_rad: alpha,
        }
    }

    #[test]
    fn increments_agree_with_the_library_functions() {
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..200 {
            let theta0 = -3.0 + 0.03 * i as f64;
            let r = reference(theta0, theta0 * 0.9, 120.0);
            for j in -40..=40 {
                let d = NEAR * j as f64 / 40.0;
                let (s, c) = r.sin_cos(theta0 + d);
                let (se, ce) = (theta0 + d).sin_cos();
                worst.0 = worst.0.max((s - se).abs()).max((c - ce).abs());
                let alpha = r.alpha_rad + NEAR_ALPHA * j as f64 / 40.0;
                let (u, w) = (130.0 * alpha.cos(), 130.0 * alpha.sin());
                worst.1 = worst.1.max((r.alpha(u, w) - w.atan2(u)).abs());
            }
        }
        assert!(worst.0 <= 2.3e-16, "sin/cos differ by {:e}", worst.0);
        assert!(worst.1 <= 4.5e-16, "alpha differs by {:e}", worst.1);
    }

    #[test]
    fn far_from_the_reference_the_library_is_used() {
        let r = reference(0.3, 0.2, 100.0);
        assert_eq!(r.sin_cos(1.3), 1.3f64.sin_cos());
        assert_eq!(r.alpha(-1.0, 2.0), 2f64.atan2(-1.0));
        // Near +-pi the angle of attack wraps: the library decides.
        let r = reference(0.0, 3.1, 100.0);
        let (u, w) = (100.0 * 3.15f64.cos(), 100.0 * 3.15f64.sin());
        assert_eq!(r.alpha(u, w), w.atan2(u));
        // Non-finite inputs fall through to the library (and stay non-finite).
        assert!(r.sin_cos(f64::NAN).0.is_nan());
        assert!(r.alpha(f64::NAN, 1.0).is_nan());
    }
}

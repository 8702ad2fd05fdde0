//! The drogue-pack envelope: subroutine DIST's line, the pack outline, signed clearance.
//!
//! Everything here is in the cap's mated body frame (x1 forward along the booster axis, z1
//! perpendicular, the seed's sign), fixed to the booster. DIST's line runs from the pack's base
//! corner at `side_angle` to the axis, converging forward; a point's `across` coordinate (DIST's
//! ZZ7) is positive outside the line and its `along` coordinate (XX7) is the distance up the side.
//! The pack outline is the trapezoid: base, both sides, flat top.

use super::vehicle::{EnvelopeData, TrackedPoint};
use nalgebra::Vector2;

/// A tracked point's position relative to the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointFix {
    /// Position in the mated body frame (x1, z1), m, from the mated CG.
    pub mated: Vector2<f64>,
    /// Distance up the pack side from its base corner, m (DIST's XX7).
    pub along_m: f64,
    /// Distance outside DIST's line, m (DIST's ZZ7; negative: crossed).
    pub across_m: f64,
    /// Signed distance to the pack outline, m (positive outside).
    pub clearance_m: f64,
}

/// The pack geometry, precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    base: Vector2<f64>,
    side_dir: Vector2<f64>,
    normal_out: Vector2<f64>,
    /// Outline vertices, counter-clockwise in (x1, z1): base-, top-, top+, base+.
    outline: [Vector2<f64>; 4],
    /// Edge `i` of the outline (from vertex `i` to the next) and 1 / its squared length.
    edges: [(Vector2<f64>, f64); 4],
    pub side_length_m: f64,
    pub check_after_s: f64,
}

impl Envelope {
    pub fn new(e: &EnvelopeData) -> Self {
        let (s, c) = e.side_angle_rad.sin_cos();
        let base = Vector2::new(e.base_corner_x1_m, e.base_corner_z1_m);
        let top = base + Vector2::new(c, -s) * e.side_length_m;
        let outline = [
            Vector2::new(base.x, -base.y),
            Vector2::new(top.x, -top.y),
            top,
            base,
        ];
        let edges = std::array::from_fn(|i| {
            let ab = outline[(i + 1) % 4] - outline[i];
            (ab, 1.0 / ab.norm_squared())
        });
        Self {
            base,
            side_dir: Vector2::new(c, -s),
            normal_out: Vector2::new(s, c),
            outline,
            edges,
            side_length_m: e.side_length_m,
            check_after_s: e.check_after_s,
        }
    }

    /// The outline's vertices (base-, top-, top+, base+), counter-clockwise, mated body frame, m.
    pub fn outline(&self) -> &[Vector2<f64>; 4] {
        &self.outline
    }

    /// Locate a point given in the mated body frame. `side` is the point's side of the axis
    /// (+1 for z1 >= 0 as the seed's corner, -1 mirrors DIST's line to the other side).
    #[inline]
    pub fn fix(&self, mated: Vector2<f64>, side: f64) -> PointFix {
        let mirror = |v: Vector2<f64>| Vector2::new(v.x, v.y * side);
        let rel = mated - mirror(self.base);
        PointFix {
            mated,
            along_m: rel.dot(&mirror(self.side_dir)),
            across_m: rel.dot(&mirror(self.normal_out)),
            clearance_m: self.signed_distance(mated),
        }
    }

    /// Signed distance from `p` to the outline: positive outside, negative inside.
    #[inline]
    pub fn signed_distance(&self, p: Vector2<f64>) -> f64 {
        self.closest(p).0
    }

    /// The gradient of [`Self::signed_distance`] at `p` (a unit vector pointing out of the
    /// pack), or `None` on the outline itself, where it is undefined.
    pub fn outline_gradient(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        let (d, nearest) = self.closest(p);
        (d != 0.0).then(|| (p - nearest) / d)
    }

    /// The unit normal of DIST's line pointing outside, on the point's `side` of the axis: the
    /// gradient of a fix's `across_m`.
    pub fn line_normal(&self, side: f64) -> Vector2<f64> {
        Vector2::new(self.normal_out.x, self.normal_out.y * side)
    }

    /// The signed distance from `p` to the outline and the outline's point nearest to `p`.
    #[inline(always)]
    fn closest(&self, p: Vector2<f64>) -> (f64, Vector2<f64>) {
        let mut inside = true;
        let mut best_squared = f64::INFINITY;
        let mut nearest = p;
        for (a, (ab, inv_length_squared)) in self.outline.iter().zip(&self.edges) {
            let ap = p - a;
            // Counter-clockwise outline: inside is to the left of every edge.
            if ab.perp(&ap) < 0.0 {
                inside = false;
            }
            let t = (ap.dot(ab) * inv_length_squared).clamp(0.0, 1.0);
            let squared = (ap - ab * t).norm_squared();
            if squared < best_squared {
                best_squared = squared;
                nearest = a + ab * t;
            }
        }
        let best = best_squared.sqrt();
        (if inside { -best } else { best }, nearest)
    }
}

/// Which side of the axis a tracked point is on.
pub fn side_of(point: &TrackedPoint) -> f64 {
    if point.z1_m < 0.0 {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env() -> Envelope {
        Envelope::new(&EnvelopeData {
            base_corner_x1_m: 0.0,
            base_corner_z1_m: 1.0,
            side_angle_rad: 0.0,
            side_length_m: 2.0,
            top_width_m: 2.0,
            check_after_s: 0.0,
        })
    }

    #[test]
    fn outline_is_counter_clockwise_and_distances_are_signed() {
        let e = env();
        // A 2 x 2 square from x1 = 0..2, z1 = -1..1.
        assert!((e.signed_distance(Vector2::new(1.0, 0.0)) + 1.0).abs() < 1e-12);
        assert!((e.signed_distance(Vector2::new(1.0, 1.5)) - 0.5).abs() < 1e-12);
        assert!((e.signed_distance(Vector2::new(3.0, 2.0)) - 2f64.sqrt()).abs() < 1e-12);
        let f = e.fix(Vector2::new(0.5, 1.25), 1.0);
        assert!((f.along_m - 0.5).abs() < 1e-12 && (f.across_m - 0.25).abs() < 1e-12);
        let m = e.fix(Vector2::new(0.5, -1.25), -1.0);
        assert!((m.along_m - 0.5).abs() < 1e-12 && (m.across_m - 0.25).abs() < 1e-12);
    }

    #[test]
    fn gradients_match_finite_differences() {
        let e = env();
        let points = [(1.0, 1.5), (3.0, 2.0), (1.0, 0.2), (-0.5, -0.3), (0.3, 0.9)];
        for (x, z) in points {
            let p = Vector2::new(x, z);
            let g = e.outline_gradient(p).unwrap();
            let eps = 1e-6;
            let dx = (e.signed_distance(p + Vector2::new(eps, 0.0))
                - e.signed_distance(p - Vector2::new(eps, 0.0)))
                / (2.0 * eps);
            let dz = (e.signed_distance(p + Vector2::new(0.0, eps))
                - e.signed_distance(p - Vector2::new(0.0, eps)))
                / (2.0 * eps);
            assert!(
                (g.x - dx).abs() < 1e-6 && (g.y - dz).abs() < 1e-6,
                "{p:?}: {g:?}"
            );
        }
        assert!(e.outline_gradient(Vector2::new(1.0, 1.0)).is_none());
        // DIST's line normal is the gradient of `across` on either side.
        for side in [1.0, -1.0] {
            let p = Vector2::new(0.5, 1.25 * side);
            let n = e.line_normal(side);
            let across = |q: Vector2<f64>| e.fix(q, side).across_m;
            let d = (across(p + n * 1e-6) - across(p - n * 1e-6)) / 2e-6;
            assert!((d - 1.0).abs() < 1e-9, "{d}");
        }
    }
}

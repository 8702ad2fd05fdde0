//! The drogue-pack envelope: subroutine DIST's line, the pack outline, signed clearance.
//!
//! Everything here is in the cap's mated body frame (x1 forward along the booster axis, z1
//! perpendicular, the report's sign), fixed to the booster. DIST's line runs from the pack's base
//! corner at `side_angle` to the axis, converging forward; a point's `across` coordinate (DIST's
//! ZZ7) is positive outside the line and its `along` coordinate (XX7) is the distance up the side.
//! The pack outline is the trapezoid (base, both sides, flat top) unless the vehicle file gives
//! its own.

use super::geometry::{Outline, OutlinePoint};
use super::ModelError;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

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

/// The drogue-pack envelope, in the cap's initial (mated) body frame, as the vehicle file gives
/// it (section `[envelope]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeData {
    /// Base corner of the pack side, body x1, m (XX2).
    pub base_corner_x1_m: f64,
    /// Base corner of the pack side, body z1, m (ZZ2).
    pub base_corner_z1_m: f64,
    /// Angle of the pack side to the cap axis, rad (PP), converging toward the axis forward.
    pub side_angle_rad: f64,
    /// Length of the pack side, m (FLEN).
    pub side_length_m: f64,
    /// Width of the pack's flat top across the axis, m (TLEN).
    pub top_width_m: f64,
    /// The whole-outline contact check starts at exactly this elapsed time, s, on the
    /// continuous trajectory (0: from separation); before it the clearance is tracked and
    /// reported (`pre_check`). DIST keeps the report's own 0.0195313 s gate.
    pub check_after_s: f64,
}

impl EnvelopeData {
    /// The pack outline DIST's geometry implies: the trapezoid of the base, both sides of
    /// `side_length_m` at `side_angle_rad` from the base corners at `+-base_corner_z1_m`, and
    /// the flat top; mated body frame, counter-clockwise in (x1, z1).
    pub fn trapezoid(&self) -> Vec<OutlinePoint> {
        let point = |name: &str, p: Vector2<f64>, edge: &str| OutlinePoint {
            name: name.into(),
            x1_m: p.x,
            z1_m: p.y,
            edge: Some(edge.into()),
        };
        let [base_minus, top_minus, top_plus, base_plus] = self.trapezoid_vertices();
        vec![
            point("base_corner_minus_z1", base_minus, "side_minus_z1"),
            point("top_corner_minus_z1", top_minus, "top"),
            point("top_corner_plus_z1", top_plus, "side_plus_z1"),
            point("base_corner_plus_z1", base_plus, "base"),
        ]
    }

    /// The vertices of [`Self::trapezoid`], in its order.
    fn trapezoid_vertices(&self) -> [Vector2<f64>; 4] {
        let (s, c) = self.side_angle_rad.sin_cos();
        let base = Vector2::new(self.base_corner_x1_m, self.base_corner_z1_m);
        let top = base + Vector2::new(c, -s) * self.side_length_m;
        [
            Vector2::new(base.x, -base.y),
            Vector2::new(top.x, -top.y),
            top,
            base,
        ]
    }
}

/// The pack, precomputed: DIST's line and the pack outline.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    base: Vector2<f64>,
    side_dir: Vector2<f64>,
    normal_out: Vector2<f64>,
    /// The pack outline, mated body frame.
    outline: Outline,
    pub side_length_m: f64,
    pub check_after_s: f64,
}

impl Envelope {
    /// DIST's line from `e`, and the pack outline: `outline` when the vehicle file gives one,
    /// otherwise [`EnvelopeData::trapezoid`].
    pub fn new(e: &EnvelopeData, outline: Option<&[OutlinePoint]>) -> Result<Self, ModelError> {
        let (s, c) = e.side_angle_rad.sin_cos();
        let outline = match outline {
            Some(points) => Outline::new("pack_outline", points)?,
            None => Outline::new("envelope (pack trapezoid)", &e.trapezoid())?,
        };
        if !outline.is_region() {
            return Err(ModelError::InvalidTable {
                table: "pack_outline".into(),
                rule: "needs at least three points (the pack is a region)".into(),
            });
        }
        Ok(Self {
            base: Vector2::new(e.base_corner_x1_m, e.base_corner_z1_m),
            side_dir: Vector2::new(c, -s),
            normal_out: Vector2::new(s, c),
            outline,
            side_length_m: e.side_length_m,
            check_after_s: e.check_after_s,
        })
    }

    /// Make this envelope the one [`Self::new`] builds from `e` and `outline`, where they are
    /// `template`'s data with the pack moved along x1 (a dispersed CG), reusing this envelope's
    /// buffers: the pack outline's vertices are computed from `e` or `outline` as [`Self::new`]
    /// computes them and moved into `template`'s outline by [`Outline::assign_moved`] (the same
    /// parts, no new split), so nothing is allocated once this envelope has `template`'s shape.
    pub fn assign_moved(
        &mut self,
        template: &Envelope,
        e: &EnvelopeData,
        outline: Option<&[OutlinePoint]>,
    ) -> Result<(), ModelError> {
        let (s, c) = e.side_angle_rad.sin_cos();
        match outline {
            Some(points) => self.outline.assign_moved(
                "pack_outline",
                &template.outline,
                points.iter().map(|p| Vector2::new(p.x1_m, p.z1_m)),
            )?,
            None => self.outline.assign_moved(
                "envelope (pack trapezoid)",
                &template.outline,
                e.trapezoid_vertices(),
            )?,
        }
        self.base = Vector2::new(e.base_corner_x1_m, e.base_corner_z1_m);
        self.side_dir = Vector2::new(c, -s);
        self.normal_out = Vector2::new(s, c);
        self.side_length_m = e.side_length_m;
        self.check_after_s = e.check_after_s;
        Ok(())
    }

    /// The pack outline, mated body frame (x1, z1), m.
    pub fn outline(&self) -> &Outline {
        &self.outline
    }

    /// Locate a point given in the mated body frame. `side` is the point's side of the axis
    /// (+1 for z1 >= 0 as the report's corner, -1 mirrors DIST's line to the other side).
    #[inline]
    pub fn fix(&self, mated: Vector2<f64>, side: f64) -> PointFix {
        let (along_m, across_m) = self.along_across(mated, side);
        PointFix {
            mated,
            along_m,
            across_m,
            clearance_m: self.signed_distance(mated),
        }
    }

    /// DIST's coordinates of a mated-frame point: distance up the side from the base corner and
    /// distance outside the line, on the point's `side` of the axis.
    #[inline]
    pub fn along_across(&self, mated: Vector2<f64>, side: f64) -> (f64, f64) {
        let mirror = |v: Vector2<f64>| Vector2::new(v.x, v.y * side);
        let rel = mated - mirror(self.base);
        (
            rel.dot(&mirror(self.side_dir)),
            rel.dot(&mirror(self.normal_out)),
        )
    }

    /// Signed distance from `p` to the pack outline: positive outside, negative inside.
    #[inline]
    pub fn signed_distance(&self, p: Vector2<f64>) -> f64 {
        self.outline.signed_distance(p)
    }

    /// The gradient of [`Self::signed_distance`] at `p` (a unit vector pointing out of the
    /// pack), or `None` on the outline itself, where it is undefined.
    pub fn outline_gradient(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        self.outline.gradient(p)
    }

    /// The unit normal of DIST's line pointing outside, on the point's `side` of the axis: the
    /// gradient of a fix's `across_m`.
    pub fn line_normal(&self, side: f64) -> Vector2<f64> {
        Vector2::new(self.normal_out.x, self.normal_out.y * side)
    }
}

/// Which side of the axis a point at body `z1_m` is on (+1 or -1).
pub fn side_of(z1_m: f64) -> f64 {
    if z1_m < 0.0 {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env() -> Envelope {
        Envelope::new(
            &EnvelopeData {
                base_corner_x1_m: 0.0,
                base_corner_z1_m: 1.0,
                side_angle_rad: 0.0,
                side_length_m: 2.0,
                top_width_m: 2.0,
                check_after_s: 0.0,
            },
            None,
        )
        .unwrap()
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

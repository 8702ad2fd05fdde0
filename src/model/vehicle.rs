//! The vehicle: mass properties, geometry, tracked points, the cap and pack outlines, the
//! drogue-pack envelope and the aerodynamic tables, in SI, as read from a vehicle data file (`config/vehicles/*.toml`).

use super::aero::{AeroData, AeroTables};
use super::envelope::Envelope;
pub use super::envelope::EnvelopeData;
use super::geometry::{Feature, Outline, OutlinePoint};
use super::{require_finite, require_positive, require_range, ModelError};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The built-in vehicle: the SRB nose cap of the report's run 0464.
pub const BUILTIN_SRB_NOSE_CAP: &str = include_str!("../../config/vehicles/srb_nose_cap.toml");

/// Mass and pitch inertia.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassProperties {
    /// Cap mass, kg (the report's WT/G).
    pub mass_kg: f64,
    /// Pitch moment of inertia about the CG, kg m^2 (XI).
    pub pitch_inertia_kg_m2: f64,
}

/// Body geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Body length, m (XLENG).
    pub length_m: f64,
    /// Reference diameter, m (REFD): the moment reference length and the dX/D denominator.
    pub reference_diameter_m: f64,
    /// Reference area, m^2 (AREA): aerodynamic forces and the pressure force act on it.
    pub reference_area_m2: f64,
    /// CG station as a fraction of the length aft of the nose (CGP).
    pub cg_fraction_from_nose: f64,
    /// Centre-of-pressure station as a fraction of the length aft of the nose (CPP).
    pub cp_fraction_from_nose: f64,
    /// CG to the base plane, m (XCONE): points P and Q lie this far aft of the CG.
    pub base_offset_m: f64,
    /// Centre line to the base edge, m (ZCONE).
    pub base_half_width_m: f64,
}

/// A point of the cap whose clearance from the pack is checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedPoint {
    /// Name published with a contact (`point_name`).
    pub name: String,
    /// Body x1 from the CG, m (XX1).
    pub x1_m: f64,
    /// Body z1 from the CG, m (ZZ1).
    pub z1_m: f64,
}

/// Factors on the aerodynamic coefficients (a dispersion's `cn_scale`, `ca_scale`, `cm_scale`),
/// applied to the coefficients the tables give, where the forces are formed: the tables
/// themselves are built once, from the data as written. 1 (the default, not written) leaves the
/// coefficients exactly as the tables give them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroScale {
    /// Factor on every normal-force coefficient CN.
    #[serde(default = "one")]
    pub cn: f64,
    /// Factor on every axial-force coefficient CA.
    #[serde(default = "one")]
    pub ca: f64,
    /// Factor on every pitching-moment coefficient CM.
    #[serde(default = "one")]
    pub cm: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for AeroScale {
    fn default() -> Self {
        Self {
            cn: 1.0,
            ca: 1.0,
            cm: 1.0,
        }
    }
}

impl AeroScale {
    /// All three factors 1.
    pub fn is_unit(&self) -> bool {
        *self == Self::default()
    }
}

/// A vehicle data file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleData {
    /// Human-readable name.
    pub name: String,
    pub mass_properties: MassProperties,
    pub geometry: Geometry,
    pub tracked_points: Vec<TrackedPoint>,
    /// The cap's outline in the pitch plane, body frame from the CG, checked for contact against
    /// the pack outline (every vertex of each against the other). Absent: the tracked points
    /// (points only, as the report's DIST).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cap_outline: Vec<OutlinePoint>,
    pub envelope: EnvelopeData,
    /// The pack's outline, mated body frame. Absent: the trapezoid `envelope` describes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pack_outline: Vec<OutlinePoint>,
    /// The tables as written (shared: a dispersed copy of the vehicle does not copy them).
    pub aero: Arc<AeroData>,
    /// Factors on the coefficients (default 1: the tables as written).
    #[serde(default, skip_serializing_if = "AeroScale::is_unit")]
    pub aero_scale: AeroScale,
}

impl VehicleData {
    /// Set every number of this data to `base`'s (mass properties, geometry, coordinates of the
    /// points and outlines, the envelope, the coefficient factors) and share its tables, without
    /// allocating: for a copy of `base` whose numbers a dispersion's run has changed (the names
    /// are left as they are; a copy of another shape is made `base`'s copy again).
    pub fn copy_numbers_from(&mut self, base: &VehicleData) {
        if self.tracked_points.len() != base.tracked_points.len()
            || self.cap_outline.len() != base.cap_outline.len()
            || self.pack_outline.len() != base.pack_outline.len()
        {
            *self = base.clone();
            return;
        }
        self.mass_properties = base.mass_properties.clone();
        self.geometry = base.geometry.clone();
        for (p, b) in self.tracked_points.iter_mut().zip(&base.tracked_points) {
            (p.x1_m, p.z1_m) = (b.x1_m, b.z1_m);
        }
        let outlines = self.cap_outline.iter_mut().chain(&mut self.pack_outline);
        for (p, b) in outlines.zip(base.cap_outline.iter().chain(&base.pack_outline)) {
            (p.x1_m, p.z1_m) = (b.x1_m, b.z1_m);
        }
        self.envelope = base.envelope.clone();
        if !Arc::ptr_eq(&self.aero, &base.aero) {
            self.aero = base.aero.clone();
        }
        self.aero_scale = base.aero_scale;
    }

    /// Move the CG to `fraction` of the body length aft of the nose, keeping every body point
    /// and the pack where they physically are: their coordinates from the CG (the base plane,
    /// the tracked points, the outlines, the pack's base corner) shift by the same amount.
    /// Returns that amount (added to each body point's `x1_m`), m.
    pub fn move_cg(&mut self, fraction: f64) -> f64 {
        // Moving the CG aft by s moves every body point forward by s relative to it.
        let shift = (fraction - self.geometry.cg_fraction_from_nose) * self.geometry.length_m;
        self.geometry.cg_fraction_from_nose = fraction;
        self.geometry.base_offset_m -= shift;
        for p in &mut self.tracked_points {
            p.x1_m += shift;
        }
        for p in self.cap_outline.iter_mut().chain(&mut self.pack_outline) {
            p.x1_m += shift;
        }
        self.envelope.base_corner_x1_m += shift;
        shift
    }
}

/// A validated vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    pub data: VehicleData,
    /// The tables built from `data.aero` (shared between a vehicle and its dispersed copies).
    pub aero: Arc<AeroTables>,
    /// The drogue-pack envelope (DIST's line and the pack outline), precomputed.
    pub envelope: Envelope,
    /// The cap outline, body frame from the CG (m), precomputed.
    pub cap: Outline,
}

impl Vehicle {
    /// Validate vehicle data: every dimension finite and positive where it must be, tables sound.
    pub fn new(data: VehicleData) -> Result<Self, ModelError> {
        let aero = Arc::new(AeroTables::from_shared(data.aero.clone())?);
        Self::with_tables(data, aero)
    }

    /// A vehicle from `data` whose tables `aero` are already built and validated (a dispersed
    /// copy of a vehicle shares its tables): everything but the tables is validated as by
    /// [`Self::new`], and the tables' data replaces `data.aero`.
    pub fn with_tables(mut data: VehicleData, aero: Arc<AeroTables>) -> Result<Self, ModelError> {
        validate_scalars(&data)?;
        if !Arc::ptr_eq(&data.aero, aero.shared_data()) {
            data.aero = aero.shared_data().clone();
        }
        let envelope = Envelope::new(
            &data.envelope,
            (!data.pack_outline.is_empty()).then_some(&data.pack_outline[..]),
        )?;
        let cap = if data.cap_outline.is_empty() {
            let points: Vec<OutlinePoint> = data
                .tracked_points
                .iter()
                .map(|p| OutlinePoint {
                    name: p.name.clone(),
                    x1_m: p.x1_m,
                    z1_m: p.z1_m,
                    edge: None,
                })
                .collect();
            Outline::new("tracked_points (as the cap outline)", &points)?
        } else {
            Outline::new("cap_outline", &data.cap_outline)?
        };
        if data.envelope.check_after_s == 0.0 {
            if let Some(o) = withdrawal_overlap(&cap, envelope.outline()) {
                return Err(ModelError::InvalidTable {
                    table: "cap_outline and pack_outline".into(),
                    rule: format!(
                        "with envelope.check_after_s = 0 the outlines must not overlap at mating \
                         nor anywhere along a pure axial withdrawal, but cap `{}` and pack `{}` \
                         overlap by {:.4} m at {:.4} m of axial travel; correct the outlines or \
                         start the check window later (check_after_s > 0)",
                        cap.feature_name(o.cap_feature),
                        envelope.outline().feature_name(o.pack_feature),
                        o.depth_m,
                        o.travel_m
                    ),
                });
            }
        }
        Ok(Self {
            data,
            aero,
            envelope,
            cap,
        })
    }

    /// A dispersed copy of this vehicle: `data` is this vehicle's data with changed scalars
    /// (mass properties, CP, coefficient factors) and, when `shift_x1_m` is given, its body
    /// points moved by it along x1 by one [`VehicleData::move_cg`]. Validated as
    /// [`Self::with_tables`], sharing this vehicle's tables; the outlines are this vehicle's
    /// moved ([`Outline::assign_moved`]: the same outlines, without splitting them into convex
    /// parts again). [`Self::redisperse`] does the same in place.
    pub fn dispersed(
        &self,
        data: VehicleData,
        shift_x1_m: Option<f64>,
    ) -> Result<Self, ModelError> {
        let mut v = Self {
            data,
            aero: self.aero.clone(),
            envelope: self.envelope.clone(),
            cap: self.cap.clone(),
        };
        v.redisperse(self, shift_x1_m)?;
        Ok(v)
    }

    /// [`Self::dispersed`] in place: this vehicle, whose `data` has been made `base`'s data with
    /// changed scalars and (by `shift_x1_m`) moved body points, becomes
    /// `base.dispersed(data, shift_x1_m)`, reusing its outlines' buffers (a dispersion's runs
    /// on one thread write each run's inputs into one vehicle: see
    /// [`VehicleData::copy_numbers_from`]). On an error the vehicle is left part-way: its data
    /// is to be set again before it is used.
    pub fn redisperse(
        &mut self,
        base: &Vehicle,
        shift_x1_m: Option<f64>,
    ) -> Result<(), ModelError> {
        validate_scalars(&self.data)?;
        if !Arc::ptr_eq(&self.data.aero, base.aero.shared_data()) {
            self.data.aero = base.aero.shared_data().clone();
        }
        if !Arc::ptr_eq(&self.aero, &base.aero) {
            self.aero = base.aero.clone();
        }
        let data = &self.data;
        self.envelope.assign_moved(
            &base.envelope,
            &data.envelope,
            (!data.pack_outline.is_empty()).then_some(&data.pack_outline[..]),
        )?;
        let dx = shift_x1_m.unwrap_or(0.0);
        let cap = base.cap.vertices().iter();
        match shift_x1_m {
            Some(_) => self.cap.assign_moved(
                "cap_outline",
                &base.cap,
                cap.map(|v| nalgebra::Vector2::new(v.x + dx, v.y)),
            ),
            None => self
                .cap
                .assign_moved("cap_outline", &base.cap, cap.copied()),
        }
    }

    /// The built-in SRB nose cap.
    pub fn srb_nose_cap() -> Self {
        // The built-in file is part of the program and is checked by the test suite.
        let data: VehicleData =
            toml::from_str(BUILTIN_SRB_NOSE_CAP).expect("built-in vehicle file parses");
        Self::new(data).expect("built-in vehicle file is valid")
    }

    /// The pack outline in the booster frame (REP-103 x, z = x1, -z1 of the mated frame), m.
    pub fn pack_outline_booster(&self) -> Vec<nalgebra::Vector2<f64>> {
        flip_z(self.envelope.outline().vertices())
    }

    /// The cap outline in the cap's own frame (REP-103 x, z = x1, -z1 from the CG), m.
    pub fn cap_outline_cap_frame(&self) -> Vec<nalgebra::Vector2<f64>> {
        flip_z(self.cap.vertices())
    }

    /// The tracked points in the cap's own frame (REP-103 x, z = x1, -z1 from the CG), m.
    pub fn tracked_points_cap_frame(&self) -> Vec<nalgebra::Vector2<f64>> {
        let body: Vec<_> = self
            .data
            .tracked_points
            .iter()
            .map(|p| nalgebra::Vector2::new(p.x1_m, p.z1_m))
            .collect();
        flip_z(&body)
    }

    /// Mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.data.mass_properties.mass_kg
    }

    /// Pitch inertia, kg m^2.
    pub fn inertia_kg_m2(&self) -> f64 {
        self.data.mass_properties.pitch_inertia_kg_m2
    }

    /// The report's C1P = -L (CGP - CPP), m: the normal force's moment arm about the CG.
    pub fn c1p_m(&self) -> f64 {
        let g = &self.data.geometry;
        -g.length_m * (g.cg_fraction_from_nose - g.cp_fraction_from_nose)
    }
}

/// Every check of [`Vehicle::with_tables`] but the outlines' and the tables'.
fn validate_scalars(data: &VehicleData) -> Result<(), ModelError> {
    let m = &data.mass_properties;
    require_positive("mass_properties.mass_kg", m.mass_kg)?;
    require_positive("mass_properties.pitch_inertia_kg_m2", m.pitch_inertia_kg_m2)?;
    let g = &data.geometry;
    require_positive("geometry.length_m", g.length_m)?;
    require_positive("geometry.reference_diameter_m", g.reference_diameter_m)?;
    require_positive("geometry.reference_area_m2", g.reference_area_m2)?;
    let frac = "must lie within 0..1 (a fraction of the body length aft of the nose)";
    require_range(
        "geometry.cg_fraction_from_nose",
        g.cg_fraction_from_nose,
        0.0,
        1.0,
        frac,
    )?;
    require_range(
        "geometry.cp_fraction_from_nose",
        g.cp_fraction_from_nose,
        0.0,
        1.0,
        frac,
    )?;
    require_positive("geometry.base_offset_m", g.base_offset_m)?;
    require_positive("geometry.base_half_width_m", g.base_half_width_m)?;
    if data.tracked_points.is_empty() {
        return Err(ModelError::InvalidTable {
            table: "tracked_points".into(),
            rule: "needs at least one point (the thruster-post corner)".into(),
        });
    }
    for (i, p) in data.tracked_points.iter().enumerate() {
        for (axis, value) in [("x1_m", p.x1_m), ("z1_m", p.z1_m)] {
            if !value.is_finite() {
                require_finite(&format!("tracked_points[{i}].{axis}"), value)?;
            }
        }
    }
    let e = &data.envelope;
    require_finite("envelope.base_corner_x1_m", e.base_corner_x1_m)?;
    require_positive("envelope.base_corner_z1_m", e.base_corner_z1_m)?;
    require_range(
        "envelope.side_angle_rad",
        e.side_angle_rad,
        0.0,
        std::f64::consts::FRAC_PI_2 - 1e-6,
        "must lie within 0..pi/2 rad",
    )?;
    require_positive("envelope.side_length_m", e.side_length_m)?;
    require_positive("envelope.top_width_m", e.top_width_m)?;
    require_range(
        "envelope.check_after_s",
        e.check_after_s,
        0.0,
        f64::MAX,
        "must be a finite number, zero or more",
    )?;
    let s = &data.aero_scale;
    require_finite("aero_scale.cn", s.cn)?;
    require_finite("aero_scale.ca", s.ca)?;
    require_finite("aero_scale.cm", s.cm)?;
    Ok(())
}

/// The deepest overlap of the outlines on a pure axial withdrawal (see [`withdrawal_overlap`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WithdrawalOverlap {
    pub cap_feature: Feature,
    pub pack_feature: Feature,
    /// How deep the outlines overlap there, m (positive).
    pub depth_m: f64,
    /// The cap's axial travel from mating there, m.
    pub travel_m: f64,
}

/// Sample spacing of the withdrawal's travel, m.
const WITHDRAWAL_SPACING_M: f64 = 1e-3;

/// The outlines' deepest overlap, if any, with the cap at mating and then moved straight forward
/// along its axis (+x1; the mated frame is the body frame) until it is wholly ahead of the pack:
/// every vertex of each outline against the other, as the contact check. The travel is sampled
/// every [`WITHDRAWAL_SPACING_M`]; a signed distance moves no faster than the travel, so an
/// interval whose samples' smaller value less half its width is not above zero may hold an
/// overlap, and is searched for its least value (golden section); none is missed that is wider
/// than the search's tolerance (some 1e-9 m).
pub fn withdrawal_overlap(cap: &Outline, pack: &Outline) -> Option<WithdrawalOverlap> {
    let cap_min = cap
        .vertices()
        .iter()
        .map(|v| v.x)
        .fold(f64::INFINITY, f64::min);
    let pack_max = pack
        .vertices()
        .iter()
        .map(|v| v.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let travel = (pack_max - cap_min).max(0.0) + WITHDRAWAL_SPACING_M;
    let n = (travel / WITHDRAWAL_SPACING_M).ceil() as usize;
    let ds = travel / n as f64;
    let shift = |d: f64| nalgebra::Vector2::new(d, 0.0);
    // Each mover: its position at travel d, in the frame of the outline it is checked against.
    let caps = cap
        .vertices()
        .iter()
        .enumerate()
        .map(|(i, v)| (true, i, *v));
    let packs = cap.is_region().then(|| {
        pack.vertices()
            .iter()
            .enumerate()
            .map(|(i, v)| (false, i, *v))
    });
    let mut worst: Option<(f64, f64, bool, usize)> = None;
    for (is_cap, i, v) in caps.chain(packs.into_iter().flatten()) {
        let g = |d: f64| {
            if is_cap {
                pack.signed_distance(v + shift(d))
            } else {
                cap.signed_distance(v - shift(d))
            }
        };
        let mut prev = (0.0, g(0.0));
        let mut consider = |d: f64, value: f64| {
            if value < 0.0 && worst.is_none_or(|w| value < w.0) {
                worst = Some((value, d, is_cap, i));
            }
        };
        consider(prev.0, prev.1);
        for j in 1..=n {
            let d = j as f64 * ds;
            let value = g(d);
            consider(d, value);
            if prev.1.min(value) - 0.5 * ds <= 0.0 {
                let (at, least) = golden_least(&g, prev.0, d);
                consider(at, least);
            }
            prev = (d, value);
        }
    }
    let (value, d, is_cap, i) = worst?;
    let (cap_feature, pack_feature) = if is_cap {
        (
            Feature::Vertex(i),
            pack.nearest(cap.vertices()[i] + shift(d)).feature,
        )
    } else {
        (
            cap.nearest(pack.vertices()[i] - shift(d)).feature,
            Feature::Vertex(i),
        )
    };
    Some(WithdrawalOverlap {
        cap_feature,
        pack_feature,
        depth_m: -value,
        travel_m: d,
    })
}

/// The least of `g` on [a, b] by golden section, ends included.
fn golden_least(g: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_9;
    let ends = [(a, g(a)), (b, g(b))];
    let (mut a, mut b) = (a, b);
    let (mut c, mut d) = (b - R * (b - a), a + R * (b - a));
    let (mut gc, mut gd) = (g(c), g(d));
    for _ in 0..40 {
        if gc < gd {
            (b, d, gd) = (d, c, gc);
            c = b - R * (b - a);
            gc = g(c);
        } else {
            (a, c, gc) = (c, d, gd);
            d = a + R * (b - a);
            gd = g(d);
        }
    }
    let inner = if gc < gd { (c, gc) } else { (d, gd) };
    ends.into_iter()
        .fold(inner, |m, x| if x.1 < m.1 { x } else { m })
}

/// The report's (x1, z1) as REP-103 (x, z): z up is -z1.
fn flip_z(v: &[nalgebra::Vector2<f64>]) -> Vec<nalgebra::Vector2<f64>> {
    v.iter()
        .map(|p| nalgebra::Vector2::new(p.x, -p.y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_vehicle_is_consistent_with_the_deck() {
        let v = Vehicle::srb_nose_cap();
        let g = &v.data.geometry;
        // AREA = pi REFD^2 / 4 (the report's own consistency, within its 4 digits).
        let area = std::f64::consts::PI * g.reference_diameter_m.powi(2) / 4.0;
        assert!((area / g.reference_area_m2 - 1.0).abs() < 1e-3);
        // XCONE = (1 - CGP) XLENG.
        assert!(((1.0 - g.cg_fraction_from_nose) * g.length_m - g.base_offset_m).abs() < 1e-9);
        // ZCONE = 34 in against REFD / 2 = 34.015 in.
        assert!((g.base_half_width_m - g.reference_diameter_m / 2.0).abs() < 0.0005);
        // The pack's top width agrees with the side: 2 (ZZ2 - FLEN sin PP) = TLEN within 0.5 in.
        let e = &v.data.envelope;
        let top = 2.0 * (e.base_corner_z1_m - e.side_length_m * e.side_angle_rad.sin());
        assert!((top - e.top_width_m).abs() < 0.0127, "{top}");
        // The cap outline: one region of five convex pieces (each post, each wall, the nose);
        // the pack: one.
        assert_eq!(v.cap.vertices().len(), 12);
        assert_eq!(v.cap.parts().len(), 5, "{:?}", v.cap.parts());
        assert_eq!(v.envelope.outline().parts().len(), 1);
    }

    /// A dispersed copy (the cap outline moved, not split again) is the vehicle built again
    /// from the same data, for both built-in outlines and CG moves either way.
    #[test]
    fn a_dispersed_copy_is_the_vehicle_built_again() {
        let dist = include_str!("../../config/vehicles/srb_nose_cap_dist.toml");
        for text in [BUILTIN_SRB_NOSE_CAP, dist] {
            let base = Vehicle::new(toml::from_str(text).unwrap()).unwrap();
            let cg = base.data.geometry.cg_fraction_from_nose;
            let mut reused = base.clone();
            for k in 0..=400 {
                let mut d = base.data.clone();
                d.mass_properties.mass_kg *= 1.0 + 1e-4 * k as f64;
                let shift = (k % 3 != 0).then(|| d.move_cg(cg + (k as f64 - 200.0) * 1.37e-4));
                let fast = base.dispersed(d.clone(), shift).unwrap();
                // One vehicle dispersed again and again in place.
                reused.data.copy_numbers_from(&d);
                reused.redisperse(&base, shift).unwrap();
                let full = Vehicle::with_tables(d, base.aero.clone()).unwrap();
                assert_eq!(fast, full, "step {k}");
                assert_eq!(reused, full, "step {k}");
                let bits = |o: &Outline| -> Vec<u64> {
                    o.vertices()
                        .iter()
                        .flat_map(|v| [v.x.to_bits(), v.y.to_bits()])
                        .chain(o.parts().iter().flatten().flat_map(|l| {
                            [
                                l.normal.x.to_bits(),
                                l.normal.y.to_bits(),
                                l.offset.to_bits(),
                            ]
                        }))
                        .collect()
                };
                assert_eq!(bits(&fast.cap), bits(&full.cap), "step {k}");
                assert_eq!(bits(&reused.cap), bits(&full.cap), "step {k}");
                let pack = |v: &Vehicle| bits(v.envelope.outline());
                assert_eq!(pack(&fast), pack(&full), "step {k}");
                assert_eq!(pack(&reused), pack(&full), "step {k}");
            }
            let mut d = base.data.clone();
            d.mass_properties.mass_kg = -1.0;
            let e = base.dispersed(d, None).unwrap_err().to_string();
            assert!(e.contains("mass_properties.mass_kg"), "{e}");
        }
    }
}

//! The case inputs a sweep varies or a dispersion draws, by name, and how a value of one is
//! applied to a [`Case`] (and read back from it, so a campaign can check what it applied).
//!
//! Every name carries its unit: SI, with angles in degrees where the name says `_deg` (and in
//! radians where it says `_rad`). An angle without a unit in its name is refused, so that no one
//! has to guess. Vehicle parameters are applied to a copy of the case's vehicle that shares its
//! aerodynamic tables (built and validated once; the coefficient factors are applied where the
//! model forms the forces) and moves its outlines with the CG, its scalars checked again by
//! [`Vehicle::redisperse`]; an [`Applier`] keeps one such copy and writes every application into
//! it in place. Nothing here knows an equation of motion or the geometry.

use super::AnalysisError;
use crate::config::case::resolve_atmosphere;
use crate::model::units::PA_PER_PSF;
use crate::model::vehicle::AeroScale;
use crate::model::{AeroMode, Case, ModelError, Vehicle};
use std::borrow::Borrow;
use std::sync::Arc;

/// A case input that can be varied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    /// Angle of attack of the mated booster and cap (the report's ALPH).
    AngleOfAttack,
    /// Dynamic pressure (DYNPR).
    DynamicPressure,
    /// Flight-path angle, climbing positive (GAMMA).
    FlightPathAngle,
    /// Initial pitch rate (THID).
    PitchRate,
    /// Separation velocity increment (DV).
    DeltaV,
    /// Geometric altitude: density and gravity from the US Standard Atmosphere 1976 and
    /// inverse-square gravity (the dynamic pressure is held, so the airspeed follows).
    Altitude,
    /// Air density (RHO).
    AirDensity,
    /// Gravity (G).
    Gravity,
    /// 1: free flight (the sled test, no afterbody), 0: afterbody present.
    FreeFlight,
    /// Cap mass (WT/G).
    Mass,
    /// Pitch moment of inertia about the CG (XI).
    PitchInertia,
    /// CG station as a fraction of the body length aft of the nose (CGP). Moving the CG keeps
    /// every body point and the pack where they physically are: their coordinates from the CG
    /// (points P, Q, the tracked corner, the pack's base corner) shift by the same amount.
    CgFraction,
    /// Centre-of-pressure station as a fraction of the body length aft of the nose (CPP).
    CpFraction,
    /// Factor on every normal-force coefficient CN.
    CnScale,
    /// Factor on every axial-force coefficient CA.
    CaScale,
    /// Factor on every pitching-moment coefficient CM.
    CmScale,
}

impl Quantity {
    /// Whether this is an input of the vehicle (its data), not of the conditions or options.
    pub fn is_vehicle(self) -> bool {
        matches!(
            self,
            Quantity::Mass
                | Quantity::PitchInertia
                | Quantity::CgFraction
                | Quantity::CpFraction
                | Quantity::CnScale
                | Quantity::CaScale
                | Quantity::CmScale
        )
    }

    /// The canonical name (the first spelling in the table, in the model's unit or degrees).
    pub fn canonical(self) -> &'static str {
        SPELLINGS
            .iter()
            .find(|s| s.quantity == self)
            .map(|s| s.name)
            .unwrap_or("unnamed")
    }
}

/// One accepted spelling of a quantity: its name, the quantity, and the unit the name is in
/// (`Unit`: the model's own (rad, Pa, m, kg, ...), degrees, or a factor to the model's).
struct Spelling {
    name: &'static str,
    quantity: Quantity,
    unit: Unit,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    /// The model's own unit.
    Same,
    /// Degrees (or degrees per second) in the name, radians in the model.
    Degrees,
    /// A factor from the name's unit to the model's.
    Factor(f64),
}

const SPELLINGS: &[Spelling] = &[
    sp(
        "angle_of_attack_deg",
        Quantity::AngleOfAttack,
        Unit::Degrees,
    ),
    sp("alpha_deg", Quantity::AngleOfAttack, Unit::Degrees),
    sp("aoa_deg", Quantity::AngleOfAttack, Unit::Degrees),
    sp("angle_of_attack_rad", Quantity::AngleOfAttack, Unit::Same),
    sp("alpha_rad", Quantity::AngleOfAttack, Unit::Same),
    sp("dynamic_pressure_pa", Quantity::DynamicPressure, Unit::Same),
    sp("dynamic_pressure", Quantity::DynamicPressure, Unit::Same),
    sp("q_pa", Quantity::DynamicPressure, Unit::Same),
    sp(
        "dynamic_pressure_psf",
        Quantity::DynamicPressure,
        Unit::Factor(PA_PER_PSF),
    ),
    sp(
        "flight_path_angle_deg",
        Quantity::FlightPathAngle,
        Unit::Degrees,
    ),
    sp("gamma_deg", Quantity::FlightPathAngle, Unit::Degrees),
    sp(
        "flight_path_angle_rad",
        Quantity::FlightPathAngle,
        Unit::Same,
    ),
    sp("gamma_rad", Quantity::FlightPathAngle, Unit::Same),
    sp("pitch_rate_deg_s", Quantity::PitchRate, Unit::Degrees),
    sp("pitch_rate_rad_s", Quantity::PitchRate, Unit::Same),
    sp("delta_v_mps", Quantity::DeltaV, Unit::Same),
    sp("delta_v", Quantity::DeltaV, Unit::Same),
    sp("dv_mps", Quantity::DeltaV, Unit::Same),
    sp("altitude_m", Quantity::Altitude, Unit::Same),
    sp("altitude", Quantity::Altitude, Unit::Same),
    sp("air_density_kg_m3", Quantity::AirDensity, Unit::Same),
    sp("air_density", Quantity::AirDensity, Unit::Same),
    sp("rho_kg_m3", Quantity::AirDensity, Unit::Same),
    sp("gravity_mps2", Quantity::Gravity, Unit::Same),
    sp("gravity", Quantity::Gravity, Unit::Same),
    sp("free_flight", Quantity::FreeFlight, Unit::Same),
    sp("mass_kg", Quantity::Mass, Unit::Same),
    sp("mass", Quantity::Mass, Unit::Same),
    sp("pitch_inertia_kg_m2", Quantity::PitchInertia, Unit::Same),
    sp("inertia_kg_m2", Quantity::PitchInertia, Unit::Same),
    sp("inertia", Quantity::PitchInertia, Unit::Same),
    sp("cg_fraction_from_nose", Quantity::CgFraction, Unit::Same),
    sp("cg_fraction", Quantity::CgFraction, Unit::Same),
    sp("cgp", Quantity::CgFraction, Unit::Same),
    sp("cp_fraction_from_nose", Quantity::CpFraction, Unit::Same),
    sp("cp_fraction", Quantity::CpFraction, Unit::Same),
    sp("cpp", Quantity::CpFraction, Unit::Same),
    sp("cn_scale", Quantity::CnScale, Unit::Same),
    sp("ca_scale", Quantity::CaScale, Unit::Same),
    sp("cm_scale", Quantity::CmScale, Unit::Same),
];

const fn sp(name: &'static str, quantity: Quantity, unit: Unit) -> Spelling {
    Spelling {
        name,
        quantity,
        unit,
    }
}

/// Angle names that are refused because they do not say their unit.
const UNITLESS_ANGLES: &[(&str, &str)] = &[
    ("angle_of_attack", "angle_of_attack_deg"),
    ("alpha", "alpha_deg"),
    ("aoa", "aoa_deg"),
    ("flight_path_angle", "flight_path_angle_deg"),
    ("gamma", "gamma_deg"),
    ("pitch_rate", "pitch_rate_deg_s"),
];

/// The names and units, for `--help` and error messages.
pub const NAMES_HELP: &str = "\
angle_of_attack_deg (alpha_deg; or angle_of_attack_rad), \
dynamic_pressure_pa (q_pa; or dynamic_pressure_psf, lb/ft^2), \
flight_path_angle_deg (gamma_deg; or _rad), pitch_rate_deg_s (or pitch_rate_rad_s), \
delta_v_mps, altitude_m (density and gravity from US Standard Atmosphere 1976; dynamic \
pressure held), air_density_kg_m3, gravity_mps2, free_flight (0 = afterbody present, \
1 = sled), mass_kg, pitch_inertia_kg_m2 (inertia_kg_m2), cg_fraction_from_nose (cgp; body \
points and the pack stay in place), cp_fraction_from_nose (cpp), cn_scale, ca_scale, cm_scale \
(factors on the aerodynamic coefficients, nominal 1)";

/// A named input: the name as the user wrote it, what it is, and its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The name as given (the column name in outputs).
    pub name: String,
    pub quantity: Quantity,
    unit: Unit,
}

impl Param {
    /// Look a name up; the error lists the accepted names.
    pub fn parse(name: &str) -> Result<Self, AnalysisError> {
        let key = name.trim();
        if let Some(s) = SPELLINGS.iter().find(|s| s.name == key) {
            return Ok(Self {
                name: key.to_string(),
                quantity: s.quantity,
                unit: s.unit,
            });
        }
        if let Some((_, better)) = UNITLESS_ANGLES.iter().find(|(n, _)| *n == key) {
            return Err(AnalysisError::input(format!(
                "'{key}' does not say its unit: write '{better}' (degrees) or the '_rad' form"
            )));
        }
        Err(AnalysisError::input(format!(
            "unknown input name '{key}'; the names are: {NAMES_HELP}"
        )))
    }

    /// Convert a value in this name's unit to the model's unit.
    pub fn to_model(&self, value: f64) -> f64 {
        match self.unit {
            Unit::Same => value,
            Unit::Degrees => value.to_radians(),
            Unit::Factor(k) => value * k,
        }
    }

    /// Convert a value in the model's unit to this name's unit.
    pub fn from_model(&self, value: f64) -> f64 {
        match self.unit {
            Unit::Same => value,
            Unit::Degrees => value.to_degrees(),
            Unit::Factor(k) => value / k,
        }
    }

    /// The value this input has in `case`, in the name's unit (`None` for the altitude, which
    /// a case does not keep: it holds the density and gravity derived from it). Scale factors
    /// are 1 for the case itself.
    pub fn nominal(&self, case: &Case) -> Option<f64> {
        let c = &case.conditions;
        let d = &case.vehicle.data;
        let model = match self.quantity {
            Quantity::AngleOfAttack => c.angle_of_attack_rad,
            Quantity::DynamicPressure => c.dynamic_pressure_pa,
            Quantity::FlightPathAngle => c.flight_path_angle_rad,
            Quantity::PitchRate => c.pitch_rate_rad_s,
            Quantity::DeltaV => c.delta_v_mps,
            Quantity::Altitude => return None,
            Quantity::AirDensity => c.air_density_kg_m3,
            Quantity::Gravity => c.gravity_mps2,
            Quantity::FreeFlight => match case.options.aero_mode {
                AeroMode::FreeFlight => 1.0,
                AeroMode::Proximity => 0.0,
            },
            Quantity::Mass => d.mass_properties.mass_kg,
            Quantity::PitchInertia => d.mass_properties.pitch_inertia_kg_m2,
            Quantity::CgFraction => d.geometry.cg_fraction_from_nose,
            Quantity::CpFraction => d.geometry.cp_fraction_from_nose,
            Quantity::CnScale | Quantity::CaScale | Quantity::CmScale => 1.0,
        };
        Some(self.from_model(model))
    }

    /// A scale factor of `case` relative to `base` (NaN unless both use the same tables).
    fn scale_of(&self, case: &Case, base: &Case, pick: fn(&AeroScale) -> f64) -> f64 {
        if !Arc::ptr_eq(&case.vehicle.aero, &base.vehicle.aero) {
            return f64::NAN;
        }
        pick(&case.vehicle.data.aero_scale) / pick(&base.vehicle.data.aero_scale)
    }

    /// The value this input has in `case`, read back from the case's own data, relative to
    /// `base` for the scale factors (the ratio of the factors, the tables being the same). For the
    /// altitude: `value` if the case's density and gravity are the standard ones at `value`,
    /// NaN otherwise.
    pub fn applied(&self, case: &Case, base: &Case, value: f64) -> f64 {
        match self.quantity {
            Quantity::Altitude => {
                match resolve_atmosphere(Some(self.to_model(value)), None, None) {
                    Ok((rho, g))
                        if rho == case.conditions.air_density_kg_m3
                            && g == case.conditions.gravity_mps2 =>
                    {
                        value
                    }
                    _ => f64::NAN,
                }
            }
            Quantity::CnScale => self.scale_of(case, base, |s| s.cn),
            Quantity::CaScale => self.scale_of(case, base, |s| s.ca),
            Quantity::CmScale => self.scale_of(case, base, |s| s.cm),
            _ => self.nominal(case).unwrap_or(f64::NAN),
        }
    }
}

/// Apply `values` (each in its name's unit) to a copy of `base`. Conditions are checked with
/// the model's rules and the vehicle is validated again; errors name the input and the rule.
pub fn apply<P: Borrow<Param>>(base: &Case, values: &[(P, f64)]) -> Result<Case, AnalysisError> {
    let mut applier = Applier::new(base);
    applier.apply(values)?;
    Ok(applier.into_case())
}

/// Values applied to one base case again and again (a campaign's runs on one thread), each
/// time as [`apply`] applies them, without building a case: the case is this applier's, made
/// `base`'s again before each application, and its vehicle, when the values change it, is one
/// vehicle of this applier's own whose numbers are written in place and whose outlines are moved
/// in place ([`Vehicle::redisperse`]): once made, an application allocates nothing.
#[derive(Debug, Clone)]
pub struct Applier {
    base: Case,
    case: Case,
    /// The vehicle the vehicle inputs are written into (made on first need; between
    /// applications only this applier and the last case hold it).
    vehicle: Option<Arc<Vehicle>>,
}

impl Applier {
    pub fn new(base: &Case) -> Self {
        Self {
            base: base.clone(),
            case: base.clone(),
            vehicle: None,
        }
    }

    /// The base case.
    pub fn base(&self) -> &Case {
        &self.base
    }

    /// The case of the last application (`base` before the first).
    pub fn case(&self) -> &Case {
        &self.case
    }

    /// Apply `values` to the base case, as [`apply`] does: the case returned is the one
    /// [`apply`] returns, until the next application.
    pub fn apply<P: Borrow<Param>>(
        &mut self,
        values: &[(P, f64)],
    ) -> Result<&mut Case, AnalysisError> {
        let base = &self.base;
        let case = &mut self.case;
        case.name.clone_from(&base.name);
        case.vehicle = base.vehicle.clone();
        case.pressure = base.pressure.clone();
        case.conditions = base.conditions;
        case.options = base.options;
        let mut vehicle = values
            .iter()
            .any(|(p, _)| p.borrow().quantity.is_vehicle())
            .then(|| own_vehicle(&mut self.vehicle, base));
        // How far the body points moved along x1, and by how many CG moves (after one, the
        // outlines are moved; after more the vehicle is built again).
        let mut shift_x1_m = None;
        let mut cg_moves = 0;
        // The altitude first, so that a density or gravity given beside it wins (as in case
        // files).
        let altitude = |p: &P| p.borrow().quantity == Quantity::Altitude;
        let ordered = values
            .iter()
            .filter(|(p, _)| altitude(p))
            .chain(values.iter().filter(|(p, _)| !altitude(p)));
        for (param, value) in ordered {
            let param: &Param = param.borrow();
            let value = *value;
            if !value.is_finite() {
                return Err(AnalysisError::input(format!(
                    "{} = {value}: must be a finite number",
                    param.name
                )));
            }
            let v = param.to_model(value);
            let c = &mut case.conditions;
            match param.quantity {
                Quantity::AngleOfAttack => c.angle_of_attack_rad = v,
                Quantity::DynamicPressure => c.dynamic_pressure_pa = v,
                Quantity::FlightPathAngle => c.flight_path_angle_rad = v,
                Quantity::PitchRate => c.pitch_rate_rad_s = v,
                Quantity::DeltaV => c.delta_v_mps = v,
                Quantity::Altitude => {
                    let (rho, g) = resolve_atmosphere(Some(v), None, None).map_err(|e| {
                        AnalysisError::input(format!("{} = {value}: {e}", param.name))
                    })?;
                    c.air_density_kg_m3 = rho;
                    c.gravity_mps2 = g;
                }
                Quantity::AirDensity => c.air_density_kg_m3 = v,
                Quantity::Gravity => c.gravity_mps2 = v,
                Quantity::FreeFlight => {
                    case.options.aero_mode = if value == 1.0 {
                        AeroMode::FreeFlight
                    } else if value == 0.0 {
                        AeroMode::Proximity
                    } else {
                        return Err(AnalysisError::input(format!(
                            "{} = {value}: must be 0 (afterbody present) or 1 (free flight)",
                            param.name
                        )));
                    }
                }
                q => {
                    if let Some(vehicle) = vehicle.as_deref_mut() {
                        let d = &mut vehicle.data;
                        match q {
                            Quantity::Mass => d.mass_properties.mass_kg = v,
                            Quantity::PitchInertia => d.mass_properties.pitch_inertia_kg_m2 = v,
                            Quantity::CgFraction => {
                                shift_x1_m = Some(d.move_cg(v));
                                cg_moves += 1;
                            }
                            Quantity::CpFraction => d.geometry.cp_fraction_from_nose = v,
                            Quantity::CnScale => d.aero_scale.cn *= v,
                            Quantity::CaScale => d.aero_scale.ca *= v,
                            Quantity::CmScale => d.aero_scale.cm *= v,
                            _ => {}
                        }
                    }
                }
            }
        }
        let vehicle_error = |e: ModelError| {
            AnalysisError::input(format!("{}: vehicle data: {e}", describe(values)))
        };
        if let Some(vehicle) = vehicle {
            // The tables are the base vehicle's, shared: only the changed scalars are new, and
            // the outlines moved with the CG.
            if cg_moves <= 1 {
                vehicle
                    .redisperse(&base.vehicle, shift_x1_m)
                    .map_err(vehicle_error)?;
            } else {
                *vehicle = Vehicle::with_tables(vehicle.data.clone(), base.vehicle.aero.clone())
                    .map_err(vehicle_error)?;
            }
            if let Some(v) = &self.vehicle {
                case.vehicle = v.clone();
            }
        }
        case.conditions
            .validate()
            .map_err(|e| AnalysisError::input(format!("{}: {e}", describe(values))))?;
        Ok(case)
    }

    /// The case of the last application.
    pub fn into_case(self) -> Case {
        self.case
    }
}

/// The applier's own vehicle, held by no one else, its numbers `base`'s (made a copy of
/// `base`'s vehicle on first need, or when something still holds it).
fn own_vehicle<'a>(slot: &'a mut Option<Arc<Vehicle>>, base: &Case) -> &'a mut Vehicle {
    let v = Arc::make_mut(slot.get_or_insert_with(|| Arc::new((*base.vehicle).clone())));
    v.data.copy_numbers_from(&base.vehicle.data);
    v
}

/// `name = value, ...` for messages.
pub fn describe<P: Borrow<Param>>(values: &[(P, f64)]) -> String {
    if values.is_empty() {
        return "the case".into();
    }
    values
        .iter()
        .map(|(p, v)| format!("{} = {v}", p.borrow().name))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::builtin_case;

    fn p(name: &str) -> Param {
        Param::parse(name).unwrap()
    }

    #[test]
    fn names_carry_units_and_unitless_angles_are_refused() {
        let base = builtin_case("run0464_proximity").unwrap();
        assert_eq!(p("alpha_deg").nominal(&base), Some(80.0));
        let e = Param::parse("alpha").unwrap_err().to_string();
        assert!(e.contains("alpha_deg"), "{e}");
        let e = Param::parse("wingspan").unwrap_err().to_string();
        assert!(e.contains("unknown input name 'wingspan'") && e.contains("mass_kg"));
        let q = p("dynamic_pressure_psf").nominal(&base).unwrap();
        assert!((q - 200.0).abs() < 1e-6, "{q}");
    }

    #[test]
    fn applied_values_read_back_equal() {
        let base = builtin_case("run0464_proximity").unwrap();
        let values = vec![
            (p("angle_of_attack_deg"), 70.0),
            (p("mass_kg"), 150.0),
            (p("cn_scale"), 1.1),
            (p("cm_scale"), 0.9),
            (p("cg_fraction"), 0.65),
            (p("altitude_m"), 5000.0),
            (p("free_flight"), 1.0),
        ];
        let case = apply(&base, &values).unwrap();
        for (param, v) in &values {
            let a = param.applied(&case, &base, *v);
            assert!(
                (a - v).abs() <= 1e-12 * v.abs().max(1.0),
                "{}: {a}",
                param.name
            );
        }
        assert_eq!(case.options.aero_mode, AeroMode::FreeFlight);
        // The CG moved 0.01 L forward: the base plane is 0.01 L further aft of it.
        let g = &case.vehicle.data.geometry;
        assert!((g.base_offset_m - (0.6477 + 0.01 * 1.905)).abs() < 1e-12);
    }

    /// One applier used again and again gives what a fresh copy of the base gives each time,
    /// bit for bit: vehicle inputs or none, the CG moved once or twice, an error between.
    #[test]
    fn an_applier_reused_applies_as_a_fresh_copy() {
        for name in ["run0464_proximity", "run0464_sled"] {
            let base = builtin_case(name).unwrap();
            let mut applier = Applier::new(&base);
            let sets: Vec<Vec<(Param, f64)>> = vec![
                vec![(p("mass_kg"), 140.0), (p("cg_fraction"), 0.655)],
                vec![(p("alpha_deg"), 75.0), (p("delta_v_mps"), 22.0)],
                vec![(p("mass_kg"), -1.0)],
                vec![(p("cn_scale"), 1.1), (p("cm_scale"), 0.8), (p("cgp"), 0.64)],
                vec![(p("cg_fraction"), 0.66), (p("cgp"), 0.645)],
                vec![(p("altitude_m"), 3000.0), (p("cpp"), 0.4)],
                vec![(p("cg_fraction"), 0.652), (p("ca_scale"), 1.2)],
                vec![],
            ];
            for (i, values) in sets.iter().cycle().take(3 * sets.len()).enumerate() {
                let fresh = apply(&base, values).map(|c| format!("{c:?}"));
                let reused = applier.apply(values).map(|c| format!("{c:?}"));
                match (fresh, reused) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "set {i}"),
                    (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "set {i}"),
                    (a, b) => panic!("set {i}: {a:?} against {b:?}"),
                }
            }
        }
    }

    #[test]
    fn bad_values_name_the_input_and_rule() {
        let base = builtin_case("run0464_proximity").unwrap();
        let e = apply(&base, &[(p("mass_kg"), -1.0)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mass_kg = -1") && e.contains("greater than zero"),
            "{e}"
        );
        let e = apply(&base, &[(p("free_flight"), 0.5)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("must be 0"), "{e}");
        let e = apply(&base, &[(p("alpha_deg"), 270.0)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("alpha_deg = 270") && e.contains("-180..180"),
            "{e}"
        );
    }
}

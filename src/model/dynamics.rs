//! State, initial conditions and the equations of motion of the report's section II.B.
//!
//! Frames (the report's): the inertial X1I axis is horizontal (forward), Z1I vertical, positive
//! down. Body axes: X1 along the cap axis toward the nose, Z1 perpendicular. Attitude `theta`
//! is nose-up positive from X1I. Positions X, Z are the cap CG relative to its mated position,
//! in axes that move with the (non-rotating, constant-velocity) booster, parallel to X1I, Z1I.

use super::aero::{AeroMode, Coefficients, Magnitudes};
use super::angles::Reference;
use super::tables::{Clamp, Table1};
use super::vehicle::Vehicle;
use super::{require_finite, require_positive, require_range, ModelError};
use nalgebra::{Rotation2, SVector, Vector2};
use std::sync::Arc;

/// The integrated state as a vector: `[X, Z, theta, theta_dot, U1, W1]` (m, m, rad, rad/s, m/s, m/s).
pub type StateVector = SVector<f64, 6>;

/// Index names into a [`StateVector`].
pub mod idx {
    pub const X: usize = 0;
    pub const Z: usize = 1;
    pub const THETA: usize = 2;
    pub const THETA_DOT: usize = 3;
    pub const U1: usize = 4;
    pub const W1: usize = 5;
}

/// The cap's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Elapsed time since separation, s.
    pub elapsed_s: f64,
    /// `[X, Z, theta, theta_dot, U1, W1]`.
    pub y: StateVector,
}

/// Conditions at the instant of separation (NOSECAP's DCAP inputs, in SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Angle of attack of the mated booster and cap, rad (ALPH).
    pub angle_of_attack_rad: f64,
    /// Dynamic pressure, Pa (DYNPR).
    pub dynamic_pressure_pa: f64,
    /// Flight-path angle, rad, climbing positive (GAMMA).
    pub flight_path_angle_rad: f64,
    /// Pitch rate, rad/s (THID).
    pub pitch_rate_rad_s: f64,
    /// Separation velocity increment along the cap axis, m/s (DV).
    pub delta_v_mps: f64,
    /// Air density, kg/m^3 (RHO).
    pub air_density_kg_m3: f64,
    /// Gravity, m/s^2 (G).
    pub gravity_mps2: f64,
}

/// Largest dynamic pressure accepted, Pa (well above any SRB re-entry condition).
pub const MAX_DYNAMIC_PRESSURE_PA: f64 = 1.0e6;
/// Largest separation velocity increment accepted, m/s.
pub const MAX_DELTA_V_MPS: f64 = 1.0e3;
/// Largest airspeed sqrt(2 q / rho) accepted, m/s.
pub const MAX_AIRSPEED_MPS: f64 = 2000.0;
/// Largest pitch rate accepted, rad/s.
pub const MAX_PITCH_RATE_RAD_S: f64 = 100.0;

impl Conditions {
    /// Check every field against its rule; the error names the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let pi = std::f64::consts::PI;
        require_range(
            "angle_of_attack",
            self.angle_of_attack_rad,
            -pi,
            pi,
            "must lie within -pi..pi rad (-180..180 deg)",
        )?;
        require_range(
            "dynamic_pressure",
            self.dynamic_pressure_pa,
            0.0,
            MAX_DYNAMIC_PRESSURE_PA,
            "must lie within 0..1e6 Pa",
        )?;
        require_range(
            "flight_path_angle",
            self.flight_path_angle_rad,
            -pi / 2.0,
            pi / 2.0,
            "must lie within -pi/2..pi/2 rad (-90..90 deg)",
        )?;
        require_range(
            "pitch_rate",
            self.pitch_rate_rad_s,
            -MAX_PITCH_RATE_RAD_S,
            MAX_PITCH_RATE_RAD_S,
            "must lie within -100..100 rad/s",
        )?;
        require_range(
            "delta_v",
            self.delta_v_mps,
            0.0,
            MAX_DELTA_V_MPS,
            "must lie within 0..1000 m/s (the thrusters push the cap forward)",
        )?;
        require_positive("air_density", self.air_density_kg_m3)?;
        require_range(
            "air_density",
            self.air_density_kg_m3,
            0.0,
            10.0,
            "must lie within 0..10 kg/m^3",
        )?;
        if self.airspeed_mps() > MAX_AIRSPEED_MPS {
            return Err(ModelError::InvalidValue {
                field: "dynamic_pressure".into(),
                value: self.dynamic_pressure_pa,
                rule: "gives an airspeed sqrt(2 q / rho) above 2000 m/s at this air density",
            });
        }
        require_finite("gravity", self.gravity_mps2)?;
        require_range(
            "gravity",
            self.gravity_mps2,
            0.0,
            100.0,
            "must lie within 0..100 m/s^2",
        )?;
        Ok(())
    }

    /// Free-stream speed, m/s: V = sqrt(2 DYNPR / RHO).
    pub fn airspeed_mps(&self) -> f64 {
        (2.0 * self.dynamic_pressure_pa / self.air_density_kg_m3).sqrt()
    }
}

/// Forces, moments and coefficients at one state (the report's Table 3 quantities, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// Angle of attack, rad: atan2(W1, U1).
    pub alpha_rad: f64,
    /// Dynamic pressure times reference area, N (AA).
    pub q_area_n: f64,
    pub coefficients: Coefficients,
    /// Normal force along Z1, N (FN = -AA CN).
    pub normal_n: f64,
    /// Axial force along X1, N (FA = -AA CA).
    pub axial_n: f64,
    /// Pressure force along X1, N (FP = -DPR AREA).
    pub pressure_n: f64,
    /// Aerodynamic moment, N m (XM1 = AA CM REFD).
    pub aero_moment_nm: f64,
    /// Total pitching moment about the CG, N m (the report's MOMENT = theta_ddot XI).
    pub moment_nm: f64,
    /// Axial separation from the mated position along the booster axis, m.
    pub axial_separation_m: f64,
    /// Separation ratio dX/D used for the aerodynamics.
    pub separation_ratio: f64,
    /// The pressure table was clamped at this state.
    pub pressure_clamped: bool,
    /// (sin, cos) of the attitude theta at this state, evaluated once for the derivative, the
    /// frame rotations and the tracked points.
    pub attitude_sin_cos: (f64, f64),
}

/// What the legacy step holds fixed through its Runge-Kutta stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    pub separation_ratio: f64,
    pub pressure_n: f64,
    pub axial_separation_m: f64,
    pub pressure_clamped: bool,
}

/// The right-hand side of the equations of motion for one separation: the vehicle and its
/// tables, the conditions, and the constants of the equations evaluated once.
#[derive(Debug, Clone)]
pub struct Dynamics {
    vehicle: Arc<Vehicle>,
    pressure: Arc<Table1>,
    pub mode: AeroMode,
    /// Aerodynamics on (off only for the analytic tests).
    pub aero_on: bool,
    pub gravity_mps2: f64,
    /// Booster velocity in the inertial axes, m/s (U1B, W1B).
    pub booster_velocity: Vector2<f64>,
    /// Attitude at separation, rad (TH11).
    pub theta0_rad: f64,
    /// (sin, cos) of `theta0_rad`.
    pub theta0_sin_cos: (f64, f64),
    /// 1 / mass, 1/kg.
    inv_mass: f64,
    /// 1 / pitch inertia, 1/(kg m^2).
    inv_inertia: f64,
    /// The normal force's moment arm about the CG (the report's C1P), m.
    c1p_m: f64,
    /// RHO AREA / 2: dynamic pressure times reference area per speed squared, kg/m.
    half_density_area: f64,
    reference_area_m2: f64,
    reference_diameter_m: f64,
    /// 1 / reference diameter, 1/m.
    inv_reference_diameter: f64,
    /// The vehicle's factors on (CN, CA, CM).
    aero_scale: [f64; 3],
}

impl Dynamics {
    /// The dynamics of a separation from `conditions`, and its initial state.
    pub fn new(
        vehicle: Arc<Vehicle>,
        pressure: Arc<Table1>,
        conditions: &Conditions,
        mode: AeroMode,
        aero_on: bool,
    ) -> (Self, State) {
        let (state, booster_velocity, theta0_rad) = Self::initial_state(conditions);
        let g = &vehicle.data.geometry;
        let dynamics = Self {
            mode,
            aero_on,
            gravity_mps2: conditions.gravity_mps2,
            booster_velocity,
            theta0_rad,
            theta0_sin_cos: theta0_rad.sin_cos(),
            inv_mass: 1.0 / vehicle.mass_kg(),
            inv_inertia: 1.0 / vehicle.inertia_kg_m2(),
            c1p_m: vehicle.c1p_m(),
            half_density_area: 0.5 * conditions.air_density_kg_m3 * g.reference_area_m2,
            reference_area_m2: g.reference_area_m2,
            reference_diameter_m: g.reference_diameter_m,
            inv_reference_diameter: 1.0 / g.reference_diameter_m,
            aero_scale: {
                let s = &vehicle.data.aero_scale;
                [s.cn, s.ca, s.cm]
            },
            vehicle,
            pressure,
        };
        (dynamics, state)
    }

    /// Initial state exactly as the report transforms the inputs (section II.B; listing 57-90):
    /// theta0 = ALPH + GAMMA, V = sqrt(2 DYNPR/RHO), U1I = V cos GAMMA, W1I = -V sin GAMMA,
    /// U1 = U1I cos theta0 - W1I sin theta0 + DV, W1 = U1I sin theta0 + W1I cos theta0.
    pub fn initial_state(c: &Conditions) -> (State, Vector2<f64>, f64) {
        let theta0 = c.angle_of_attack_rad + c.flight_path_angle_rad;
        let v = c.airspeed_mps();
        let booster = Vector2::new(
            v * c.flight_path_angle_rad.cos(),
            -v * c.flight_path_angle_rad.sin(),
        );
        let body = inertial_to_body(theta0) * booster;
        let mut y = StateVector::zeros();
        y[idx::THETA] = theta0;
        y[idx::THETA_DOT] = c.pitch_rate_rad_s;
        y[idx::U1] = body.x + c.delta_v_mps;
        y[idx::W1] = body.y;
        (State { elapsed_s: 0.0, y }, booster, theta0)
    }

    /// Axial separation along the mated cap axis, m: X cos theta0 - Z sin theta0.
    #[inline(always)]
    pub fn axial_separation_m(&self, y: &StateVector) -> f64 {
        let (s0, c0) = self.theta0_sin_cos;
        y[idx::X] * c0 - y[idx::Z] * s0
    }

    /// The rate of the axial separation, m/s, at state `y` with forces `f` there.
    #[inline(always)]
    pub fn axial_separation_rate_mps(&self, y: &StateVector, f: &Forces) -> f64 {
        let (s0, c0) = self.theta0_sin_cos;
        let d = self.derivative_with(y, f);
        d[idx::X] * c0 - d[idx::Z] * s0
    }

    /// The axial separations, m, ascending, at which the right-hand side has a kink: the dX/D
    /// ratios of the proximity curves (times D) and the pressure table's breakpoints. None with
    /// the aerodynamics off; the ratios only with the afterbody present.
    pub fn axial_breakpoints_m(&self) -> Vec<f64> {
        let mut b = Vec::new();
        if !self.aero_on {
            return b;
        }
        if self.mode == AeroMode::Proximity {
            let d = self.reference_diameter_m;
            b.extend(
                self.vehicle
                    .aero
                    .separation_ratio_breakpoints()
                    .iter()
                    .map(|r| r * d),
            );
        }
        if !self.pressure.is_zero() {
            b.extend_from_slice(self.pressure.x());
        }
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }

    /// The rate of |alpha|, rad/s, at state `y` with forces `f` there: d/dt atan2(W1, U1) with
    /// the sign of alpha.
    #[inline(always)]
    pub fn alpha_abs_rate_rad_s(&self, y: &StateVector, f: &Forces) -> f64 {
        let d = self.derivative_with(y, f);
        let (u1, w1) = (y[idx::U1], y[idx::W1]);
        let rate = (u1 * d[idx::W1] - w1 * d[idx::U1]) / (u1 * u1 + w1 * w1);
        if f.alpha_rad < 0.0 {
            -rate
        } else {
            rate
        }
    }

    /// The angles of attack |alpha|, rad, ascending, at which the coefficients have a kink (none
    /// with the aerodynamics off).
    pub fn alpha_breakpoints_rad(&self) -> Vec<f64> {
        if self.aero_on {
            self.vehicle.aero.alpha_breakpoints_rad().to_vec()
        } else {
            Vec::new()
        }
    }

    /// The quantities the legacy step holds: dX/D and FP at the state's position.
    #[inline(always)]
    pub fn held(&self, y: &StateVector) -> Held {
        let axial = self.axial_separation_m(y);
        let (dpr, clamp) = self.pressure.eval(axial);
        Held {
            separation_ratio: axial * self.inv_reference_diameter,
            pressure_n: -dpr * self.reference_area_m2,
            axial_separation_m: axial,
            pressure_clamped: clamp != Clamp::None,
        }
    }

    /// What the legacy step holds, from forces already evaluated at the step's start.
    #[inline(always)]
    pub fn held_from(f: &Forces) -> Held {
        Held {
            separation_ratio: f.separation_ratio,
            pressure_n: f.pressure_n,
            axial_separation_m: f.axial_separation_m,
            pressure_clamped: f.pressure_clamped,
        }
    }

    /// Forces at a state, with dX/D and FP either from its position or held.
    #[inline(always)]
    pub fn forces(&self, y: &StateVector, held: Option<&Held>) -> Forces {
        let alpha = y[idx::W1].atan2(y[idx::U1]);
        self.forces_with(y, held, y[idx::THETA].sin_cos(), alpha)
    }

    /// [`Self::forces`] at a state near `reference` (a Runge-Kutta stage near the step's start):
    /// the attitude's sine and cosine and the angle of attack from their increments.
    #[inline(always)]
    pub fn forces_near(
        &self,
        y: &StateVector,
        held: Option<&Held>,
        reference: &Reference,
    ) -> Forces {
        let alpha = reference.alpha(y[idx::U1], y[idx::W1]);
        self.forces_with(y, held, reference.sin_cos(y[idx::THETA]), alpha)
    }

    /// The angles of state `y`, whose forces are `f`, as a reference for states near it.
    #[inline(always)]
    pub fn reference(y: &StateVector, f: &Forces) -> Reference {
        Reference {
            theta_rad: y[idx::THETA],
            theta_sin_cos: f.attitude_sin_cos,
            u1_mps: y[idx::U1],
            w1_mps: y[idx::W1],
            alpha_rad: f.alpha_rad,
        }
    }

    /// [`Self::forces`] given (sin, cos) of the state's attitude and its angle of attack
    /// atan2(W1, U1), rad, already evaluated.
    #[inline(always)]
    pub fn forces_with(
        &self,
        y: &StateVector,
        held: Option<&Held>,
        attitude_sin_cos: (f64, f64),
        alpha: f64,
    ) -> Forces {
        let own;
        let h = match held {
            Some(h) => h,
            None => {
                own = self.held(y);
                &own
            }
        };
        let (u1, w1) = (y[idx::U1], y[idx::W1]);
        // CN and CM are odd in alpha: the sign is carried by the dynamic-pressure factor (an
        // exact product), off the table look-up's path.
        let sign = if alpha < 0.0 { -1.0 } else { 1.0 };
        let (q_area, m) = if self.aero_on {
            (
                self.half_density_area * (u1 * u1 + w1 * w1),
                self.vehicle
                    .aero
                    .magnitudes(alpha.abs(), h.separation_ratio, self.mode),
            )
        } else {
            (
                0.0,
                Magnitudes {
                    values: [0.0; 3],
                    alpha_clamped: false,
                    ratio_below_table: false,
                },
            )
        };
        let q_signed = q_area * sign;
        // The vehicle's factors on the coefficients (exactly 1 unless dispersed).
        let [kn, ka, km] = self.aero_scale;
        let [cn, ca, cm] = [m.values[0] * kn, m.values[1] * ka, m.values[2] * km];
        let normal = -q_signed * cn;
        let axial = -q_area * ca;
        let aero_moment = q_signed * cm * self.reference_diameter_m;
        let moment = self.c1p_m * normal + aero_moment;
        let coefficients = Coefficients {
            cn: sign * cn,
            ca,
            cm: sign * cm,
            alpha_clamped: m.alpha_clamped,
            ratio_below_table: m.ratio_below_table,
        };
        Forces {
            alpha_rad: alpha,
            q_area_n: q_area,
            coefficients,
            normal_n: normal,
            axial_n: axial,
            pressure_n: if self.aero_on { h.pressure_n } else { 0.0 },
            aero_moment_nm: aero_moment,
            moment_nm: moment,
            axial_separation_m: h.axial_separation_m,
            separation_ratio: h.separation_ratio,
            pressure_clamped: h.pressure_clamped,
            attitude_sin_cos,
        }
    }

    /// Time derivative of the state given the forces at it (section II.B):
    /// U1' = -W1 theta' - G sin theta + (FA + FP)/m,  W1' = U1 theta' + G cos theta + FN/m,
    /// theta'' = (C1P FN + XM1)/XI,  X' = U1I - U1B,  Z' = W1I - W1B.    #[inline(always)]
    pub fn derivative_with(&self, y: &StateVector, f: &Forces) -> StateVector {
        self.derivative_parts(y, f, true)
    }

    /// The derivative of attitude and body velocity only (X' = Z' = 0): the legacy step's
    /// Runge-Kutta stages, which hold the positions.
    #[inline(always)]
    pub fn attitude_velocity_derivative(&self, y: &StateVector, f: &Forces) -> StateVector {
        self.derivative_parts(y, f, false)
    }

    #[inline(always)]
    fn derivative_parts(&self, y: &StateVector, f: &Forces, positions: bool) -> StateVector {
        let theta_dot = y[idx::THETA_DOT];
        let (u1, w1) = (y[idx::U1], y[idx::W1]);
        let (s, c) = f.attitude_sin_cos;
        let g = self.gravity_mps2;
        let mut d = StateVector::zeros();
        if positions {
            // body_to_inertial(theta) with the sine and cosine already at hand.
            d[idx::X] = u1 * c + w1 * s - self.booster_velocity.x;
            d[idx::Z] = -u1 * s + w1 * c - self.booster_velocity.y;
        }
        d[idx::THETA] = theta_dot;
        d[idx::THETA_DOT] = f.moment_nm * self.inv_inertia;
        d[idx::U1] = -w1 * theta_dot - g * s + (f.axial_n + f.pressure_n) * self.inv_mass;
        d[idx::W1] = u1 * theta_dot + g * c + f.normal_n * self.inv_mass;
        d
    }

    /// Cap CG velocity in the inertial axes, m/s (U1I, W1I), at state `y`; `to_inertial` is
    /// `body_to_inertial(y[THETA])`, already at hand.
    #[inline(always)]
    pub fn inertial_velocity(&self, y: &StateVector, to_inertial: &Rotation2<f64>) -> Vector2<f64> {
        to_inertial * Vector2::new(y[idx::U1], y[idx::W1])
    }

    /// Cap CG velocity relative to the booster, m/s (U, W), as [`Self::inertial_velocity`].
    #[inline(always)]
    pub fn relative_velocity(&self, y: &StateVector, to_inertial: &Rotation2<f64>) -> Vector2<f64> {
        self.inertial_velocity(y, to_inertial) - self.booster_velocity
    }
}

/// Body -> inertial: U1I = U1 cos theta + W1 sin theta, W1I = -U1 sin theta + W1 cos theta.
/// (A rotation by -theta in the X-Z plane, Z down.)
#[inline(always)]
pub fn body_to_inertial(theta: f64) -> Rotation2<f64> {
    Rotation2::new(-theta)
}

/// [`body_to_inertial`] from (sin theta, cos theta), already evaluated.
#[inline(always)]
pub fn body_to_inertial_from((s, c): (f64, f64)) -> Rotation2<f64> {
    Rotation2::from_matrix_unchecked(nalgebra::Matrix2::new(c, s, -s, c))
}

/// Inertial -> body, the inverse of [`body_to_inertial`].
#[inline(always)]
pub fn inertial_to_body(theta: f64) -> Rotation2<f64> {
    Rotation2::new(theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_match_the_report_formulas() {
        let (u1, w1, th) = (3.0, -2.0, 0.7f64);
        let v = body_to_inertial(th) * Vector2::new(u1, w1);
        assert_eq!(
            body_to_inertial_from(th.sin_cos()) * Vector2::new(u1, w1),
            v
        );
        assert!((v.x - (u1 * th.cos() + w1 * th.sin())).abs() < 1e-14);
        assert!((v.y - (-u1 * th.sin() + w1 * th.cos())).abs() < 1e-14);
    }

    #[test]
    fn initial_state_has_the_input_angle_of_attack() {
        let c = Conditions {
            angle_of_attack_rad: 0.3,
            dynamic_pressure_pa: 9576.0,
            flight_path_angle_rad: -0.2,
            pitch_rate_rad_s: 0.1,
            delta_v_mps: 0.0,
            air_density_kg_m3: 1.2,
            gravity_mps2: 9.8,
        };
        let (s, booster, theta0) = Dynamics::initial_state(&c);
        assert!((theta0 - 0.1).abs() < 1e-15);
        assert!((s.y[idx::W1].atan2(s.y[idx::U1]) - 0.3).abs() < 1e-12);
        assert!((booster.norm() - c.airspeed_mps()).abs() < 1e-9);
        // Flight-path angle climbing positive: W1I = -V sin gamma > 0 for a descent.
        assert!(booster.y > 0.0);
    }
}

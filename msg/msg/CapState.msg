# State of the nose cap during one separation: the quantities of the NOSECAP report's Table 3
# (output parameters), in SI units. One message per integration step.
#
# Frames:
# - booster (REP-103): fixed to the booster, origin at the cap's mated centre of gravity (CG),
#   x along the booster axis toward the nose, z perpendicular to it in the pitch plane, up
#   (minus the report's Z1 at separation), y to the left. The model is planar: every y is 0.
# - nose_cap (REP-103): fixed to the cap, origin at its CG, x along the cap axis toward the
#   nose, z up (minus the report's Z1), y to the left; equal to booster at separation.
# - horizon: x horizontal forward, z up (angles measured from the horizontal).
# Rotations in the pitch plane are nose-up positive, as in the report (in REP-103 terms a
# nose-up rotation is a negative rotation about y).

# stamp: time of the sample; frame_id: the booster frame.
std_msgs/Header header

# The SeparationCommand id of this run.
uint32 command_id

# Time since separation, s (TIME).
float64 elapsed

# Integration steps taken since separation.
uint32 step

# Integration time step, s (DELT).
float64 step_size

# --- Aerodynamics ---

# Angle of attack of the cap, rad (ALPHA): atan2(-w1, u1), nose above the air velocity positive.
float64 angle_of_attack

# Dynamic pressure times reference area, N (AA).
float64 dynamic_pressure_area

# Normal force coefficient CN (report's sign), dimensionless.
float64 normal_coefficient

# Axial force coefficient CA (report's sign), dimensionless.
float64 axial_coefficient

# Pitching moment coefficient CM (the report's XCM), nose-up positive, dimensionless.
float64 moment_coefficient

# Aerodynamic normal force, N, along nose_cap z (up): minus the report's FN (FN = -AA CN is
# along Z1).
float64 normal_force

# Aerodynamic axial force, N, along nose_cap x (toward the nose): the report's FA = -AA CA.
float64 axial_force

# Force of the internal-pressure difference, N, along nose_cap x: the report's FP = -DPR AREA.
float64 pressure_force

# Aerodynamic pitching moment about the CG, N m, nose-up positive (XM1 = AA CM REFD).
float64 aero_moment

# Total pitching moment about the CG, N m, nose-up positive (MOMENT = theta_ddot XI).
float64 moment

# Distance from the CG to the centre of pressure, m (C1P).
float64 cg_to_cp

# Axial separation over reference diameter dX/D used by the proximity aerodynamics,
# dimensionless.
float64 separation_ratio

# Axial separation of the cap from its mated position along the booster axis, m.
float64 axial_separation

# --- Motion relative to the booster ---

# CG position, booster frame, m (XCG, ZCG).
geometry_msgs/Point cg

# CG velocity relative to the booster along booster x, m/s (U).
float64 u

# CG velocity relative to the booster along booster z, m/s (W).
float64 w

# Speed of the CG relative to the booster, m/s (VEL).
float64 velocity

# Point P (base edge of the cap on the report's -Z1 side, i.e. nose_cap +z), booster frame, m
# (XP, ZP).
geometry_msgs/Point point_p

# Point Q (base edge on the report's +Z1 side, i.e. nose_cap -z), booster frame, m (XQ, ZQ).
geometry_msgs/Point point_q

# Attitude of the cap relative to the booster, rad, nose-up positive (TH1 minus its value at
# separation).
float64 pitch

# Pitch rate of the cap, rad/s, nose-up positive (THD).
float64 pitch_rate

# --- Motion through the air ---

# CG velocity through the air along nose_cap x, m/s (U1).
float64 u1

# CG velocity through the air along nose_cap z (up), m/s (minus the report's W1).
float64 w1

# Attitude of the cap axis above the horizontal, rad, nose-up positive (TH1).
float64 attitude

# Flight-path angle of the cap's CG, rad, climbing positive (Flight Path angle).
float64 flight_path_angle

# Booster velocity, horizon frame: horizontal forward and vertical up components, m/s
# (U1B, minus W1B).
float64 booster_velocity_x
float64 booster_velocity_z

# --- Clearance ---

# Smallest signed distance of any tracked point to the drogue-pack outline, m, positive
# outside (booster frame, pitch plane).
float64 clearance

# true once clearance checks have started (after the vehicle's check delay).
bool checking

# State of the booster (SRB) and the air around it, from an upstream simulation or flight data.
# The node latches the latest one when a SeparationCommand arrives: it gives the initial
# conditions of the separation. SI units; angles in the pitch plane, REP-103 sense.

# stamp: time of the state; frame_id: informational (the booster's body frame).
std_msgs/Header header

# Geometric altitude above sea level, m. Gives air density and gravity when those are 0.
float64 altitude

# Free-stream dynamic pressure, Pa (the report's DYNPR).
float64 dynamic_pressure

# Angle of attack of the mated booster and cap, rad, nose above the velocity vector positive
# (the report's ALPH).
float64 angle_of_attack

# Flight-path angle of the booster, rad, climbing positive (the report's GAMMA).
float64 flight_path_angle

# Pitch rate of the booster, rad/s, nose-up positive (the report's THID).
float64 pitch_rate

# Air density, kg/m^3; 0 = from the standard atmosphere at `altitude` (the report's RHO).
float64 air_density

# Acceleration of gravity, m/s^2; 0 = from `altitude` (the report's G).
float64 gravity

# The cap's outline met the drogue pack's outline (checked continuously between the integration
# step ends). Sent once per run, at the first instant of contact, located inside the step.

# stamp: time of the contact; frame_id: the booster frame.
std_msgs/Header header

# The SeparationCommand id of this run.
uint32 command_id

# Time since separation at contact, s.
float64 elapsed

# The contact point's distance up the pack side from its base corner, m (the report's DISTIN
# coordinate, on the contact's side of the axis).
float64 distance_up_pack

# Contact point in the booster frame, m (REP-103: x along the booster axis toward the nose,
# z up in the pitch plane, y = 0; origin at the cap's mated centre of gravity).
geometry_msgs/Point point

# Speed of the cap's material point at the contact relative to the booster, m/s.
float64 relative_speed

# The cap feature in contact: a vertex or an edge name of the vehicle file's cap outline, e.g.
# thruster_post_corner_plus_z1 or inner_surface_plus_z1.
string point_name

# false when the point was already inside at the first check, so the instant could not be
# located inside a step (the values are those at the end of that step).
bool located

# The pack feature in contact: a vertex or an edge name of the pack outline, e.g. side_plus_z1,
# side_minus_z1, top, base or top_corner_plus_z1.
string pack_feature

# Unit normal of the contact in the booster frame, out of the pack toward the cap (y = 0).
geometry_msgs/Vector3 normal

# The cap point's velocity relative to the booster, m/s: along the normal (negative: closing)
# and along the tangent (the normal turned +90 deg from x toward z in the booster frame).
float64 normal_velocity
float64 tangential_velocity

# The cap's effective mass at the contact point along the normal, kg:
# 1 / (1/m + (r x n)^2 / I), r from the cap's centre of gravity, I its pitch inertia.
float64 effective_mass

# Normal impact energy 1/2 effective_mass normal_velocity^2, J.
float64 impact_energy

# A tracked point of the cap (the thruster-post corner) struck the drogue-pack envelope. Sent
# once per run, at the instant of contact located inside the integration step.

# stamp: time of the contact; frame_id: the booster frame.
std_msgs/Header header

# The SeparationCommand id of this run.
uint32 command_id

# Time since separation at contact, s.
float64 elapsed

# Distance up the pack side from its base corner, m (the report's DISTIN).
float64 distance_up_pack

# Contact point in the booster frame, m (REP-103: x along the booster axis toward the nose,
# z up in the pitch plane, y = 0; origin at the cap's mated centre of gravity).
geometry_msgs/Point point

# Speed of the point relative to the booster at contact, m/s.
float64 relative_speed

# Name of the tracked point (from the vehicle file), e.g. thruster_post_corner.
string point_name

# false when the point was already inside at the first check, so the instant could not be
# located inside a step (the values are those at the end of that step).
bool located

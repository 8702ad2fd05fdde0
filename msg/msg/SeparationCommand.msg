# Fire the nose-cap separation thrusters: start one separation from the latest BoosterState.

# stamp: time of the command; frame_id: unused.
std_msgs/Header header

# Identifier of this separation, echoed as `command_id` in every output of it. A repeated id is
# ignored.
uint32 id

# Velocity increment the thrusters give the cap along its axis, m/s (the report's DV).
float64 delta_v

# true: free flight, no afterbody (the report's sled mode, free-stream aerodynamics).
# false: proximity aerodynamics of the cap leaving the booster.
bool free_flight

# Length of the simulated separation, s; 0 = the node's `duration` parameter (default 0.16 s,
# the report's TSTOP).
float64 duration

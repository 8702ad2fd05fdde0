# Parameters of the nosecap node (ROS 2 params file: `--ros-args --params-file THIS_FILE`).
#
# `/**` applies to every node name; use `/nosecap` (or `/<namespace>/nosecap`) to target one.
# Units are SI. A bad value is refused at start with the parameter, the value and the rule;
# `ros2 param set` refuses it the same way. Changes made while a separation runs apply from
# the next separation.
/**:
  ros__parameters:
    # Pacing: 1.0 = real time (step k due at t0 + k*step), N > 1 = N times faster,
    # 0.0 = as fast as possible. Range 0..1e6. Ignored when use_sim_time is true.
    time_scale: 1.0

    # Integration step, s. The report's DELTA is 2^-8 s. Range 1e-9..1.
    step: 0.00390625

    # Run length, s, for a SeparationCommand whose `duration` is 0. The run ends at the first
    # step boundary at or after it (0.16 s -> 41 steps, 0.16015625 s). The report's TSTOP.
    duration: 0.16

    # "rk4" (classical RK4 on the full state) or "legacy" (NOSECAP's step).
    integrator: rk4

    # Vehicle data file (TOML, see config/vehicles/). Empty = the built-in SRB nose cap.
    vehicle: ""

    # Frame of cap_pose and parent of the /tf transform (REP-103: x along the booster axis
    # toward the nose, z up in the pitch plane, origin at the cap's mated CG).
    frame_id: booster

    # The cap's frame, child of frame_id in /tf.
    child_frame_id: nose_cap

    # Publish cap_pose, cap_state, /tf, markers and the SEPARATING status every Nth step
    # (the first and last steps and the contact are always published). 1..1000000.
    publish_every: 1

    # Follow /clock (rosgraph_msgs/msg/Clock, e.g. `ros2 bag play --clock`): step k is taken
    # once the clock reaches t0 + k*step; stamps are sim time. Time reads 0 until /clock.
    use_sim_time: false

    # Not a parameter to set here: `managed` (bool, default false) is read at start only, from
    # the command line (`--ros-args -p managed:=true`, or the launch file's managed:=true); it
    # makes the node a lifecycle node that starts unconfigured.

#!/usr/bin/env python3
"""A booster recovery (decelerator) sequence around the nosecap node, in rclpy.

This program is the simulator and the sequencer at once:
  1. it publishes /clock (the node runs with use_sim_time:=true) and a descending booster state
     (run 0464's flight condition from the case file, the altitude falling);
  2. it brings the managed node /nosecap to `active` (lifecycle: configure, then activate);
  3. when the booster passes the nose-cap baroswitch altitude (parameter `baroswitch_altitude`,
     default 15,700 ft = 4,785 m) it sends the `~/separate` goal;
  4. on CLEARED it goes on to the drogue: `drogue_deploy` (std_msgs/Bool, true); on CONTACT it
     takes the abort branch: `recovery_abort` (std_msgs/String, the reason). It prints the
     sequence as it goes and, last, `branch: drogue_deploy` or `branch: abort`.

Run it beside the node (ROS 2 Jazzy sourced, or the wheels of .ci/jazzy.sh, with nosecap_msgs
built by colcon):
    ros2 run nosecap nosecap node --ros-args -p managed:=true -p use_sim_time:=true
    python3 examples/recovery_sequence.py --ros-args -p case:=afterbody   # or case:=sled
"""

import math
import os
import sys
import time
import tomllib

import rclpy
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nosecap_msgs.action import Separate
from nosecap_msgs.msg import BoosterState, ClearanceStatus
from rclpy.action import ActionClient
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, String

FT = 0.3048  # m
CASE_FILES = {"sled": "run0464_sled.toml", "afterbody": "run0464_proximity.toml"}
CLOCK_STEP = 2**-8  # s of simulated time per /clock message (the node's integration step)


def case_file(name):
    """config/cases/<file> of the colcon install, or of this checkout."""
    try:
        from ament_index_python.packages import get_package_share_directory

        path = os.path.join(get_package_share_directory("nosecap"), "config", "cases", CASE_FILES[name])
        if os.path.isfile(path):
            return path
    except (ImportError, LookupError):
        pass
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config", "cases", CASE_FILES[name])


class RecoverySequence(Node):
    def __init__(self):
        super().__init__("recovery_sequence")
        self.case = self.declare_parameter("case", "afterbody").value
        self.baroswitch = self.declare_parameter("baroswitch_altitude", 15_700 * FT).value  # m
        self.altitude = self.declare_parameter("start_altitude", 4_900.0).value  # m
        self.descent_rate = self.declare_parameter("descent_rate", 150.0).value  # m/s
        self.linger = self.declare_parameter("linger", 1.0).value  # s (wall) after the branch
        with open(case_file(self.case), "rb") as f:
            self.condition = tomllib.load(f)
        self.t = 1_000.0  # simulated time, s
        self.clock = self.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.booster = self.create_publisher(BoosterState, "/booster_state", 10)
        # The branch's command, latched: a stage started later still sees it.
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.drogue = self.create_publisher(Bool, "drogue_deploy", latched)
        self.abort = self.create_publisher(String, "recovery_abort", latched)
        self.change_state = self.create_client(ChangeState, "/nosecap/change_state")
        self.get_state = self.create_client(GetState, "/nosecap/get_state")
        self.separate = ActionClient(self, Separate, "/nosecap/separate")

    def say(self, text):
        print(f"[t = {self.t - 1_000.0:6.3f} s, h = {self.altitude:7.1f} m] {text}", flush=True)

    def wait(self, future, timeout=10.0):
        rclpy.spin_until_future_complete(self, future, timeout_sec=timeout)
        if not future.done():
            raise SystemExit("no answer from /nosecap")
        return future.result()

    def tick(self):
        """Advance the simulation one clock step: /clock, then the booster state."""
        self.t += CLOCK_STEP
        self.altitude -= self.descent_rate * CLOCK_STEP
        self.clock.publish(Clock(clock=self.stamp()))
        c, a = self.condition["conditions"], self.condition["atmosphere"]
        m = BoosterState(
            altitude=self.altitude,
            dynamic_pressure=c["dynamic_pressure_pa"],
            angle_of_attack=math.radians(c["angle_of_attack_deg"]),
            flight_path_angle=math.radians(c["flight_path_angle_deg"]),
            pitch_rate=math.radians(c["pitch_rate_deg_s"]),
            air_density=a["air_density_kg_m3"],
            gravity=a["gravity_mps2"],
        )
        m.header.stamp, m.header.frame_id = self.stamp(), "srb"
        self.booster.publish(m)
        rclpy.spin_once(self, timeout_sec=0.002)

    def stamp(self):
        from builtin_interfaces.msg import Time

        return Time(sec=int(self.t), nanosec=int(round((self.t % 1.0) * 1e9)))

    def transition(self, transition_id, label):
        r = self.wait(self.change_state.call_async(ChangeState.Request(transition=Transition(id=transition_id))))
        state = self.wait(self.get_state.call_async(GetState.Request())).current_state
        self.say(f"lifecycle: {label} -> {'ok' if r.success else 'FAILED'}, /nosecap is {state.label}")
        return r.success

    def run(self):
        self.say(f"case {self.case}: {self.condition['name']}; baroswitch at {self.baroswitch:.1f} m")
        if not (self.change_state.wait_for_service(timeout_sec=20.0) and self.separate.wait_for_server(timeout_sec=20.0)):
            raise SystemExit("/nosecap (managed:=true) is not there")
        state = self.wait(self.get_state.call_async(GetState.Request())).current_state
        self.say(f"lifecycle: /nosecap is {state.label}")
        if state.id == State.PRIMARY_STATE_UNCONFIGURED and not self.transition(Transition.TRANSITION_CONFIGURE, "configure"):
            raise SystemExit("configure failed (see the node's log and /diagnostics)")
        if not self.transition(Transition.TRANSITION_ACTIVATE, "activate"):
            raise SystemExit("activate failed")

        # The booster falls until the nose-cap baroswitch closes.
        while self.altitude > self.baroswitch:
            self.tick()
        dv, free_flight = self.condition["conditions"]["delta_v_mps"], self.condition["aero_mode"] == "free_flight"
        self.say(f"baroswitch: sending ~/separate (DV {dv:.2f} m/s, {'no afterbody' if free_flight else 'afterbody'})")
        goal = Separate.Goal(id=1, delta_v=dv, free_flight=free_flight, duration=0.0)
        goal.header.stamp = self.stamp()
        sent = self.separate.send_goal_async(goal)
        while not sent.done():
            self.tick()
        handle = sent.result()
        if not handle.accepted:
            raise SystemExit("the separation goal was rejected (see the node's log)")
        self.say("separation: goal accepted, thrusters fired")
        result = handle.get_result_async()
        while not result.done():  # the node integrates as /clock advances
            self.tick()
        r = result.result().result
        self.say(f"separation: {'CONTACT' if r.contact else 'CLEARED'}, min clearance {r.min_clearance:+.4f} m")

        if r.outcome == ClearanceStatus.CLEARED:
            self.drogue.publish(Bool(data=True))
            self.say("drogue deploy: commanded on drogue_deploy")
            branch = "drogue_deploy"
        else:
            reason = f"nose cap struck the drogue pack (outcome {r.outcome}, DISTIN {r.distin:.3f} m)"
            self.abort.publish(String(data=reason))
            self.say(f"ABORT: {reason}; drogue not deployed")
            branch = "abort"
        # The simulation goes on a little, so that a stage that joins late still gets the
        # latched command.
        end = time.monotonic() + self.linger
        while time.monotonic() < end:
            self.tick()
        # The branch's command reached every subscriber before this sequencer leaves.
        for pub in (self.drogue, self.abort):
            pub.wait_for_all_acked(Duration(seconds=5))
        print(f"branch: {branch}", flush=True)


def main():
    rclpy.init(args=sys.argv)
    node = RecoverySequence()
    try:
        node.run()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()

"""Booster state and a separation command in from rclpy publishers; cap_pose, cap_state,
clearance_status and contact_event out to rclpy subscriptions; the numbers checked against
`nosecap simulate --format json` on the same case file (run 0464, sled and afterbody), and sim
time driven by an rclpy `/clock` publisher."""

import math
import time
import unittest

from support import NodeCase, booster_state, command_fields, simulate, stamp_ns, to_stamp

CASES = [("run0464_sled", 11), ("run0464_proximity", 12)]


class Topics(NodeCase):
    ROS_ARGS = ["-p", "time_scale:=0.0"]

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        from geometry_msgs.msg import PoseStamped
        from nosecap_msgs.msg import BoosterState, CapState, ClearanceStatus, ContactEvent, SeparationCommand

        n = cls.node
        cls.booster = n.create_publisher(BoosterState, "/booster_state", cls.qos(reliable=False))
        cls.command = n.create_publisher(SeparationCommand, "/separation_command", cls.qos())
        cls.got = {"pose": [], "state": [], "status": [], "contact": []}
        n.create_subscription(PoseStamped, "/cap_pose", cls.got["pose"].append, cls.qos(depth=1000))
        n.create_subscription(CapState, "/cap_state", cls.got["state"].append, cls.qos(depth=1000))
        n.create_subscription(
            ClearanceStatus, "/clearance_status", cls.got["status"].append, cls.qos(transient_local=True, depth=100)
        )
        n.create_subscription(
            ContactEvent, "/contact_event", cls.got["contact"].append, cls.qos(transient_local=True, depth=10)
        )
        cls.runs = {}

    def run_case(self, case_name, cid):
        """Publish the case's booster state and command `cid`; the final status of `cid`."""
        from nosecap_msgs.msg import ClearanceStatus, SeparationCommand

        if case_name in self.runs:
            return self.runs[case_name]
        self.wait_matched(self.booster, what="the node's booster_state reader")
        self.wait_matched(self.command, what="the node's separation_command reader")
        for _ in range(5):
            self.booster.publish(booster_state(case_name, time.time_ns()))
            self.spin_until(lambda: False, 0.02)
        dv, free_flight = command_fields(case_name)
        cmd = SeparationCommand(id=cid, delta_v=dv, free_flight=free_flight, duration=0.0)
        cmd.header.stamp = to_stamp(time.time_ns())
        self.command.publish(cmd)
        final = (ClearanceStatus.CLEARED, ClearanceStatus.CONTACT)

        def done():
            return [s for s in self.got["status"] if s.command_id == cid and s.phase in final]

        self.wait_for(done, 30.0, f"the final clearance_status of command {cid}")
        # What the node publishes before its final status has arrived by now (one writer per
        # topic, but several topics: give the others a moment).
        self.spin_until(lambda: False, 0.3)
        self.runs[case_name] = done()[0]
        return self.runs[case_name]

    def test_outcome_and_min_clearance_equal_simulate(self):
        from nosecap_msgs.msg import ClearanceStatus

        for case_name, cid in CASES:
            with self.subTest(case=case_name):
                want = simulate(case_name)
                got = self.run_case(case_name, cid)
                phase = {"cleared": ClearanceStatus.CLEARED, "contact": ClearanceStatus.CONTACT}[want["outcome"]]
                self.assertEqual(got.phase, phase)
                self.assertEqual(got.header.frame_id, "booster")
                self.assertAlmostEqual(got.min_clearance, want["min_clearance"], delta=1e-12)
                self.assertAlmostEqual(got.elapsed, want["final"]["elapsed"], delta=1e-12)

    def test_last_pose_and_state_equal_simulate(self):
        for case_name, cid in CASES:
            with self.subTest(case=case_name):
                want = simulate(case_name)["final"]
                self.run_case(case_name, cid)
                states = [s for s in self.got["state"] if s.command_id == cid]
                self.assertTrue(states, "cap_state of the run")
                last = max(states, key=lambda s: s.step)
                self.assertAlmostEqual(last.elapsed, want["elapsed"], delta=1e-12)
                self.assertAlmostEqual(last.pitch, want["theta"], delta=1e-9)
                self.assertAlmostEqual(last.pitch_rate, want["theta_dot"], delta=1e-9)
                # cap_pose carries no command id: the pose stamped with the last state's stamp.
                poses = [p for p in self.got["pose"] if stamp_ns(p.header.stamp) == stamp_ns(last.header.stamp)]
                self.assertTrue(poses, "a cap_pose with the last cap_state's stamp")
                p = poses[-1].pose
                self.assertEqual(poses[-1].header.frame_id, "booster")
                self.assertAlmostEqual(p.position.x, want["x"], delta=1e-9)
                self.assertAlmostEqual(p.position.z, want["z"], delta=1e-9)
                # Orientation: -theta about y (REP-103, y to the left; src/msgs/outputs.rs).
                self.assertAlmostEqual(-2.0 * math.atan2(p.orientation.y, p.orientation.w), want["theta"], delta=1e-9)

    def test_contact_event_equals_simulate(self):
        for case_name, cid in CASES:
            with self.subTest(case=case_name):
                want = simulate(case_name)["contact"]
                self.run_case(case_name, cid)
                events = [e for e in self.got["contact"] if e.command_id == cid]
                if want is None:
                    self.assertEqual(events, [])
                    continue
                self.assertEqual(len(events), 1, events)
                e = events[0]
                self.assertAlmostEqual(e.elapsed, want["elapsed"], delta=1e-12)
                self.assertAlmostEqual(e.distance_up_pack, want["distance_up_pack"], delta=1e-9)
                self.assertEqual(e.point_name, want["point_name"])
                self.assertEqual(e.pack_feature, want["pack_feature"])
                self.assertEqual(e.located, want["located"])
                self.assertAlmostEqual(e.relative_speed, want["relative_speed"], delta=1e-9)
                self.assertAlmostEqual(e.point.x, want["point"]["x"], delta=1e-9)
                self.assertAlmostEqual(e.point.z, want["point"]["z"], delta=1e-9)


class SimTime(NodeCase):
    """use_sim_time: the node's stamps follow an rclpy `/clock` publisher (ClockQoS, as
    `ros2 bag play --clock`), one integration step per clock message."""

    ROS_ARGS = ["-p", "use_sim_time:=true"]

    def test_run_follows_rclpy_clock(self):
        from nosecap_msgs.msg import BoosterState, ClearanceStatus, SeparationCommand
        from rosgraph_msgs.msg import Clock

        want = simulate("run0464_sled")
        steps = round(want["final"]["elapsed"] / want["step"])
        step_ns = round(want["step"] * 1e9)
        # rclcpp's ClockQoS: best effort, keep last 1 (rclpy's TimeSource reads it so too).
        clock = self.node.create_publisher(Clock, "/clock", self.qos(reliable=False, depth=1))
        booster = self.node.create_publisher(BoosterState, "/booster_state", self.qos(reliable=False))
        command = self.node.create_publisher(SeparationCommand, "/separation_command", self.qos())
        sub, status = self.collect(ClearanceStatus, "/clearance_status", self.qos(transient_local=True, depth=100))
        for ep in (clock, booster, command):
            self.wait_matched(ep, what="the node's reader")
        t0 = 500_000_000_000
        for _ in range(5):
            clock.publish(Clock(clock=to_stamp(t0)))
            self.spin_until(lambda: False, 0.02)
        for _ in range(5):
            booster.publish(booster_state("run0464_sled", t0))
            self.spin_until(lambda: False, 0.02)
        dv, free_flight = command_fields("run0464_sled")
        cmd = SeparationCommand(id=5, delta_v=dv, free_flight=free_flight, duration=0.0)
        cmd.header.stamp = to_stamp(t0)
        command.publish(cmd)
        self.spin_until(lambda: False, 0.2)
        # Without the clock moving the run must not end.
        self.assertFalse([s for s in status if s.command_id == 5 and s.phase == ClearanceStatus.CLEARED])
        for k in range(1, steps + 9):
            clock.publish(Clock(clock=to_stamp(t0 + k * step_ns)))
            self.spin_until(lambda: False, 0.01)

        def final():
            return [s for s in status if s.command_id == 5 and s.phase == ClearanceStatus.CLEARED]

        self.wait_for(final, 20.0, "the CLEARED status under sim time")
        self.assertEqual(stamp_ns(final()[0].header.stamp), t0 + steps * step_ns)
        self.assertAlmostEqual(final()[0].min_clearance, want["min_clearance"], delta=1e-12)


if __name__ == "__main__":
    unittest.main()

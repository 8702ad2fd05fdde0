"""The node's services as rclpy calls them: the `~/separate` action through
`rclpy.action.ActionClient` (feedback, result, a second goal rejected while one runs, cancel),
and the parameter services through `rclpy.parameter_client.AsyncParameterClient` (list,
describe with ranges, get, set a good and a bad value)."""

import time
import unittest

from support import NodeCase, booster_state, command_fields, simulate


class Action(NodeCase):
    # A run of 0.16 s simulated lasts about 1.6 s: long enough to send a second goal and to
    # cancel one after its first feedback.
    ROS_ARGS = ["-p", "time_scale:=0.1"]

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        from nosecap_msgs.action import Separate
        from nosecap_msgs.msg import BoosterState
        from rclpy.action import ActionClient

        cls.client = ActionClient(cls.node, Separate, "/nosecap/separate")
        booster = cls.node.create_publisher(BoosterState, "/booster_state", cls.qos(reliable=False))
        if not cls.spin_until(lambda: cls.client.server_is_ready() and booster.get_subscription_count() > 0, 30.0):
            raise AssertionError("the ~/separate action server or the booster_state reader never appeared")
        for _ in range(5):
            booster.publish(booster_state("run0464_sled", time.time_ns()))
            cls.spin_until(lambda: False, 0.02)

    def goal(self, cid):
        from nosecap_msgs.action import Separate

        dv, free_flight = command_fields("run0464_sled")
        return Separate.Goal(id=cid, delta_v=dv, free_flight=free_flight, duration=0.0)

    def test_feedback_result_and_a_rejected_second_goal(self):
        from action_msgs.msg import GoalStatus
        from nosecap_msgs.msg import ClearanceStatus

        want = simulate("run0464_sled")
        feedback = []
        h1 = self.result_of(
            self.client.send_goal_async(self.goal(31), feedback_callback=feedback.append), 10.0, "goal 31's answer"
        )
        self.assertTrue(h1.accepted)
        result = h1.get_result_async()
        h2 = self.result_of(self.client.send_goal_async(self.goal(32)), 10.0, "goal 32's answer")
        self.assertFalse(h2.accepted, "a second separation while one runs")
        r = self.result_of(result, 30.0, "goal 31's result")
        self.assertEqual(r.status, GoalStatus.STATUS_SUCCEEDED)
        self.assertEqual(r.result.outcome, ClearanceStatus.CLEARED)
        self.assertFalse(r.result.contact)
        self.assertAlmostEqual(r.result.min_clearance, want["min_clearance"], delta=1e-12)
        self.assertGreater(len(feedback), 1)
        fb = [f.feedback for f in feedback]
        self.assertEqual([f.elapsed for f in fb], sorted(f.elapsed for f in fb))
        # Feedback for each step but the last, whose status is the result; min_clearance is the
        # run's smallest so far (the current clearance before the checks start), so the last
        # feedback's is the run's when its minimum came earlier.
        self.assertAlmostEqual(fb[-1].elapsed, want["final"]["elapsed"] - want["step"], delta=1e-12)
        self.assertLess(want["min_clearance_elapsed"], fb[-1].elapsed)
        self.assertAlmostEqual(fb[-1].min_clearance, want["min_clearance"], delta=1e-12)

    def test_cancel_after_first_feedback(self):
        from action_msgs.msg import GoalStatus
        from nosecap_msgs.msg import ClearanceStatus

        # The previous test's run may still be finishing: wait until a goal is accepted.
        feedback = []
        for attempt in range(20):
            h = self.result_of(
                self.client.send_goal_async(self.goal(40 + attempt), feedback_callback=feedback.append),
                10.0,
                "a goal's answer",
            )
            if h.accepted:
                break
            self.spin_until(lambda: False, 0.5)
        self.assertTrue(h.accepted)
        result = h.get_result_async()
        self.wait_for(lambda: feedback, 10.0, "the first feedback")
        cancel = self.result_of(h.cancel_goal_async(), 10.0, "the cancel answer")
        self.assertEqual(len(cancel.goals_canceling), 1)
        self.assertEqual(bytes(cancel.goals_canceling[0].goal_id.uuid), bytes(h.goal_id.uuid))
        r = self.result_of(result, 30.0, "the canceled goal's result")
        self.assertEqual(r.status, GoalStatus.STATUS_CANCELED)
        self.assertEqual(r.result.outcome, ClearanceStatus.CANCELED)


class Parameters(NodeCase):
    ROS_ARGS = ["-p", "time_scale:=0.0", "-p", "publish_every:=2"]

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        from rclpy.parameter_client import AsyncParameterClient

        cls.params = AsyncParameterClient(cls.node, "/nosecap")
        if not cls.params.wait_for_services(timeout_sec=20.0):
            raise AssertionError("the node's parameter services never appeared")

    def test_list_equals_the_params_file(self):
        """The declared parameters are the ones config/nosecap.params.yaml documents."""
        import os

        import yaml
        from support import ROOT

        with open(os.path.join(ROOT, "config", "nosecap.params.yaml"), encoding="utf-8") as f:
            doc = yaml.safe_load(f)
        documented = set(next(iter(doc.values()))["ros__parameters"])
        r = self.result_of(self.params.list_parameters(), 10.0, "list_parameters")
        self.assertEqual(set(r.result.names), documented | {"use_sim_time"})

    def test_describe_with_ranges(self):
        from rcl_interfaces.msg import ParameterType

        r = self.result_of(
            self.params.describe_parameters(["time_scale", "step", "publish_every", "integrator"]), 10.0, "describe"
        )
        d = {x.name: x for x in r.descriptors}
        self.assertEqual(d["time_scale"].type, ParameterType.PARAMETER_DOUBLE)
        self.assertEqual(d["publish_every"].type, ParameterType.PARAMETER_INTEGER)
        self.assertEqual(d["integrator"].type, ParameterType.PARAMETER_STRING)
        # The ranges of src/ros/params.rs (SPECS).
        ie = d["publish_every"].integer_range
        self.assertEqual([(x.from_value, x.to_value, x.step) for x in ie], [(1, 1_000_000, 1)])
        st = d["step"].floating_point_range
        self.assertEqual([(x.from_value, x.to_value, x.step) for x in st], [(1e-9, 1.0, 0.0)])
        self.assertEqual(d["time_scale"].floating_point_range[0].from_value, 0.0)
        self.assertIn("rk4", d["integrator"].additional_constraints)

    def test_get_set_good_and_bad(self):
        from rclpy.parameter import Parameter, parameter_value_to_python

        def get(name):
            r = self.result_of(self.params.get_parameters([name]), 10.0, f"get {name}")
            return parameter_value_to_python(r.values[0])

        self.assertEqual(get("publish_every"), 2, "the -p value from the command line")
        self.assertEqual(get("integrator"), "rk4")
        ok = self.result_of(
            self.params.set_parameters([Parameter("publish_every", value=5)]), 10.0, "set publish_every 5"
        )
        self.assertTrue(ok.results[0].successful, ok.results[0].reason)
        self.assertEqual(get("publish_every"), 5)
        for bad, why in [
            (Parameter("publish_every", value=0), "1"),  # below the range
            (Parameter("publish_every", value="five"), "type"),  # the declared type only
            (Parameter("integrator", value="euler"), "rk4"),  # one of: rk4, legacy
        ]:
            with self.subTest(value=bad.value):
                r = self.result_of(self.params.set_parameters([bad]), 10.0, f"set {bad.name}")
                self.assertFalse(r.results[0].successful)
                self.assertIn(why, r.results[0].reason)
        self.assertEqual(get("publish_every"), 5, "a refused value changes nothing")
        self.assertEqual(get("integrator"), "rk4")


if __name__ == "__main__":
    unittest.main()

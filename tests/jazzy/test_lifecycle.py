"""The managed node (`-p managed:=true`) driven through its lifecycle from rclpy, the way
`ros2 lifecycle set` (the transition's id and label, from `~/get_available_transitions`) and
nav2's lifecycle manager (the id alone, then `~/get_state`) call it: configure, activate,
deactivate cancelling a run, cleanup, shutdown.

The truth is rcl_lifecycle itself: an rclpy `LifecycleNode` (`reference`) in the same process
takes every transition beside the node, and the two must answer alike: the states and
transitions they offer in each state, the transition graph, each transition's result, and the
pair of `~/transition_event`s each transition publishes."""

import time
import unittest

from support import NodeCase, booster_state, command_fields, simulate


def triple(t):
    """A TransitionDescription as (transition id, label, start id, goal id)."""
    return (t.transition.id, t.transition.label, t.start_state.id, t.goal_state.id)


def event(e):
    return (e.start_state.id, e.start_state.label, e.goal_state.id, e.goal_state.label)


class Lifecycle(NodeCase):
    ROS_ARGS = ["-p", "managed:=true", "-p", "time_scale:=0.1"]

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        from lifecycle_msgs.msg import TransitionEvent
        from lifecycle_msgs.srv import ChangeState, GetAvailableStates, GetAvailableTransitions, GetState
        from rclpy.lifecycle import LifecycleNode

        cls.reference = LifecycleNode("reference", context=cls.context)
        cls.executor.add_node(cls.reference)
        cls.clients = {}
        cls.events = {}
        for who in ("nosecap", "reference"):
            c = {
                "change_state": cls.node.create_client(ChangeState, f"/{who}/change_state"),
                "get_state": cls.node.create_client(GetState, f"/{who}/get_state"),
                "get_available_states": cls.node.create_client(GetAvailableStates, f"/{who}/get_available_states"),
                "get_available_transitions": cls.node.create_client(
                    GetAvailableTransitions, f"/{who}/get_available_transitions"
                ),
                "get_transition_graph": cls.node.create_client(GetAvailableTransitions, f"/{who}/get_transition_graph"),
            }
            cls.clients[who] = c
            cls.events[who] = []
            cls.node.create_subscription(
                TransitionEvent, f"/{who}/transition_event", cls.events[who].append, cls.qos(depth=100)
            )
        if not cls.spin_until(lambda: all(s.service_is_ready() for c in cls.clients.values() for s in c.values()), 30.0):
            raise AssertionError("the lifecycle services never appeared")
        cls.spin_until(
            lambda: cls.node.count_publishers("/nosecap/transition_event") > 0
            and cls.node.count_publishers("/reference/transition_event") > 0,
            20.0,
        )
        cls.addClassCleanup(cls.reference.destroy_node)

    def call(self, who, service, request=None):
        c = self.clients[who][service]
        return self.result_of(c.call_async(request or c.srv_type.Request()), 10.0, f"{who} {service}")

    def state(self, who):
        s = self.call(who, "get_state").current_state
        return (s.id, s.label)

    def offered(self, who):
        return sorted(triple(t) for t in self.call(who, "get_available_transitions").available_transitions)

    def transition(self, label, style):
        """Take the transition `label` on both nodes, as `ros2 lifecycle set` (style "cli": id and
        label of the offered transition) or nav2's manager (style "nav2": the id alone) does;
        returns the node's new state after checking both agree."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        results = {}
        for who in ("nosecap", "reference"):
            before = len(self.events[who])
            offer = [t for t in self.call(who, "get_available_transitions").available_transitions
                     if t.transition.label == label]
            self.assertEqual(len(offer), 1, f"{who} offers {label} once")
            t = offer[0].transition
            req = ChangeState.Request(transition=Transition(id=t.id, label=t.label if style == "cli" else ""))
            r = self.call(who, "change_state", req)
            self.wait_for(lambda: len(self.events[who]) >= before + 2, 10.0, f"{who}'s two transition events")
            results[who] = (r.success, self.state(who), [event(e) for e in self.events[who][before:]])
        self.assertEqual(results["nosecap"], results["reference"], label)
        self.assertTrue(results["nosecap"][0], f"{label} succeeded")
        return results["nosecap"][1]

    def test_walk_through_the_lifecycle(self):
        from action_msgs.msg import GoalStatus
        from lifecycle_msgs.msg import State
        from nosecap_msgs.action import Separate
        from nosecap_msgs.msg import BoosterState, ClearanceStatus, SeparationCommand
        from rclpy.action import ActionClient

        # The states and the transition graph: those of rcl_lifecycle.
        for service in ("get_available_states",):
            a = sorted((s.id, s.label) for s in self.call("nosecap", service).available_states)
            b = sorted((s.id, s.label) for s in self.call("reference", service).available_states)
            self.assertEqual(a, b)
        a = sorted(triple(t) for t in self.call("nosecap", "get_transition_graph").available_transitions)
        b = sorted(triple(t) for t in self.call("reference", "get_transition_graph").available_transitions)
        self.assertEqual(a, b)

        self.assertEqual(self.state("nosecap"), (State.PRIMARY_STATE_UNCONFIGURED, "unconfigured"))
        self.assertEqual(self.offered("nosecap"), self.offered("reference"))

        booster = self.node.create_publisher(BoosterState, "/booster_state", self.qos(reliable=False))
        command = self.node.create_publisher(SeparationCommand, "/separation_command", self.qos())
        sub, status = self.collect(ClearanceStatus, "/clearance_status", self.qos(transient_local=True, depth=100))
        client = ActionClient(self.node, Separate, "/nosecap/separate")
        self.wait_matched(booster)
        self.wait_matched(command)
        self.wait_for(client.server_is_ready, 20.0, "the ~/separate server")
        dv, free_flight = command_fields("run0464_sled")

        def send_booster():
            for _ in range(5):
                booster.publish(booster_state("run0464_sled", time.time_ns()))
                self.spin_until(lambda: False, 0.02)

        # configure, as `ros2 lifecycle set /nosecap configure`.
        self.assertEqual(self.transition("configure", "cli"), (State.PRIMARY_STATE_INACTIVE, "inactive"))
        self.assertEqual(self.offered("nosecap"), self.offered("reference"))
        # Inactive: a command is REJECTED with detail `inactive`, a goal is rejected.
        send_booster()
        command.publish(SeparationCommand(id=61, delta_v=dv, free_flight=free_flight, duration=0.0))
        self.wait_for(lambda: [s for s in status if s.command_id == 61], 10.0, "the answer to command 61")
        s61 = [s for s in status if s.command_id == 61][-1]
        self.assertEqual((s61.phase, s61.detail), (ClearanceStatus.REJECTED, "inactive"))
        h = self.result_of(
            client.send_goal_async(Separate.Goal(id=62, delta_v=dv, free_flight=free_flight)), 10.0, "goal 62"
        )
        self.assertFalse(h.accepted, "a goal while inactive")

        # activate, as nav2's lifecycle manager (the id alone).
        self.assertEqual(self.transition("activate", "nav2"), (State.PRIMARY_STATE_ACTIVE, "active"))
        send_booster()
        want = simulate("run0464_sled")
        h = self.result_of(
            client.send_goal_async(Separate.Goal(id=63, delta_v=dv, free_flight=free_flight)), 10.0, "goal 63"
        )
        self.assertTrue(h.accepted, "a goal while active")
        r = self.result_of(h.get_result_async(), 30.0, "goal 63's result")
        self.assertEqual(r.result.outcome, ClearanceStatus.CLEARED)
        self.assertAlmostEqual(r.result.min_clearance, want["min_clearance"], delta=1e-12)

        # deactivate during a run: the run is CANCELED.
        feedback = []
        h = self.result_of(
            client.send_goal_async(Separate.Goal(id=64, delta_v=dv, free_flight=free_flight),
                                   feedback_callback=feedback.append),
            10.0,
            "goal 64",
        )
        self.assertTrue(h.accepted)
        result = h.get_result_async()
        self.wait_for(lambda: feedback, 10.0, "goal 64's first feedback")
        self.assertEqual(self.transition("deactivate", "cli"), (State.PRIMARY_STATE_INACTIVE, "inactive"))
        r = self.result_of(result, 30.0, "goal 64's result")
        self.assertEqual(r.status, GoalStatus.STATUS_CANCELED)
        self.assertEqual(r.result.outcome, ClearanceStatus.CANCELED)
        self.wait_for(
            lambda: [s for s in status if s.command_id == 64 and s.phase == ClearanceStatus.CANCELED],
            10.0,
            "the CANCELED status of run 64",
        )

        # cleanup, then shutdown from unconfigured.
        self.assertEqual(self.transition("cleanup", "nav2"), (State.PRIMARY_STATE_UNCONFIGURED, "unconfigured"))
        self.assertEqual(self.offered("nosecap"), self.offered("reference"))
        self.assertEqual(self.transition("shutdown", "cli"), (State.PRIMARY_STATE_FINALIZED, "finalized"))
        self.assertEqual(self.offered("nosecap"), [])
        # Finalized: nothing more to take; a request is answered success false, as rclcpp_lifecycle
        # does (rclpy's LifecycleNode raises instead, so the reference is not asked).
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        r = self.call("nosecap", "change_state", ChangeState.Request(transition=Transition(id=Transition.TRANSITION_CONFIGURE)))
        self.assertFalse(r.success)
        self.assertEqual(self.state("nosecap"), (State.PRIMARY_STATE_FINALIZED, "finalized"))
        self.node.destroy_subscription(sub)


if __name__ == "__main__":
    unittest.main()

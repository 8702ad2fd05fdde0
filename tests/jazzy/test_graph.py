"""The node on the ROS graph as rclpy (rcl, rmw_fastrtps_cpp) sees it: its name, its topics with
their types, the hash each endpoint announces against the one rclpy's own endpoint of the same
type carries, its services, `~/get_type_description` against rclpy's own type description
service, `/diagnostics`, and a late `markers_static` subscriber."""

import unittest

from support import NodeCase, rihs01

# The node's topics (src/engine/topics.rs, the one table) with the direction rclpy should see.
PUBLISHED = {
    "/cap_pose": "geometry_msgs/msg/PoseStamped",
    "/cap_state": "nosecap_msgs/msg/CapState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/markers": "visualization_msgs/msg/MarkerArray",
    "/markers_static": "visualization_msgs/msg/MarkerArray",
    "/clearance_status": "nosecap_msgs/msg/ClearanceStatus",
    "/contact_event": "nosecap_msgs/msg/ContactEvent",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}
SUBSCRIBED = {
    "/booster_state": "nosecap_msgs/msg/BoosterState",
    "/separation_command": "nosecap_msgs/msg/SeparationCommand",
}
# rcl's parameter services and the ones the node adds, as `ros2 service list` names them.
SERVICES = {
    "/nosecap/describe_parameters": "rcl_interfaces/srv/DescribeParameters",
    "/nosecap/get_parameter_types": "rcl_interfaces/srv/GetParameterTypes",
    "/nosecap/get_parameters": "rcl_interfaces/srv/GetParameters",
    "/nosecap/list_parameters": "rcl_interfaces/srv/ListParameters",
    "/nosecap/set_parameters": "rcl_interfaces/srv/SetParameters",
    "/nosecap/set_parameters_atomically": "rcl_interfaces/srv/SetParametersAtomically",
    "/nosecap/get_type_description": "type_description_interfaces/srv/GetTypeDescription",
}


def msg_class(type_name):
    """The Python class of `pkg/msg/Type`, or None when no wheel here carries the package
    (tf2_msgs is not on PyPI)."""
    import importlib

    pkg, _, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(pkg + ".msg"), name)
    except ImportError:
        return None


class Graph(NodeCase):
    ROS_ARGS = ["-p", "time_scale:=0.0"]

    def names_and_types(self, getter):
        return {name: types for name, types in getter("nosecap", "/")}

    def test_node_name_and_namespace(self):
        self.assertIn(("nosecap", "/"), self.node.get_node_names_and_namespaces())
        self.assertIn("/nosecap", self.node.get_fully_qualified_node_names())

    def test_topics_by_node(self):
        want_pub = dict(PUBLISHED)
        self.wait_for(
            lambda: set(want_pub) <= set(self.names_and_types(self.node.get_publisher_names_and_types_by_node)),
            20.0,
            "every publisher of the node",
        )
        pubs = self.names_and_types(self.node.get_publisher_names_and_types_by_node)
        for topic, ty in want_pub.items():
            with self.subTest(topic=topic):
                self.assertEqual(pubs[topic], [ty])
        self.wait_for(
            lambda: set(SUBSCRIBED) <= set(self.names_and_types(self.node.get_subscriber_names_and_types_by_node)),
            20.0,
            "every subscription of the node",
        )
        subs = self.names_and_types(self.node.get_subscriber_names_and_types_by_node)
        for topic, ty in SUBSCRIBED.items():
            with self.subTest(topic=topic):
                self.assertEqual(subs[topic], [ty])
        # No /clock reader unless use_sim_time.
        self.assertNotIn("/clock", subs)

    def test_services_by_node(self):
        def services():
            return dict(self.node.get_service_names_and_types_by_node("nosecap", "/"))

        self.wait_for(lambda: set(SERVICES) <= set(services()), 20.0, "the node's services")
        got = services()
        for name, ty in SERVICES.items():
            with self.subTest(service=name):
                self.assertEqual(got[name], [ty])
        for part, ty in [
            ("send_goal", "nosecap_msgs/action/Separate_SendGoal"),
            ("get_result", "nosecap_msgs/action/Separate_GetResult"),
            ("cancel_goal", "action_msgs/srv/CancelGoal"),
        ]:
            with self.subTest(action_service=part):
                self.assertEqual(got.get(f"/nosecap/separate/_action/{part}"), [ty])

    def test_type_hash_of_every_endpoint_equals_rclpys_own(self):
        """Each endpoint's USER_DATA hash, as rcl reads it, against the hash rclpy's own
        endpoint of that type carries (from the Jazzy wheels' and the colcon-built typesupport)."""
        checked = []
        for direction, table in (("publisher", PUBLISHED), ("subscription", SUBSCRIBED)):
            for topic, ty in table.items():
                cls = msg_class(ty)
                if cls is None:
                    print(f"\n  {topic} ({ty}): no rclpy type here; its hash is checked by tests/it/msgs_hashes.rs")
                    continue
                with self.subTest(topic=topic):
                    theirs = self.endpoint_hash(topic, direction)
                    probe = self.node.create_publisher(cls, f"/jazzy_suite/probe{len(checked)}", 1)
                    mine = self.endpoint_hash(probe.topic_name, "publisher", node="jazzy_suite")
                    self.node.destroy_publisher(probe)
                    self.assertTrue(mine.startswith("RIHS01_"), mine)
                    self.assertEqual(theirs, mine, f"{topic} {ty}")
                    checked.append(topic)
        self.assertGreaterEqual(len(checked), 9, checked)

    def endpoint_hash(self, topic, direction, node="nosecap"):
        get = (
            self.node.get_publishers_info_by_topic
            if direction == "publisher"
            else self.node.get_subscriptions_info_by_topic
        )

        def find():
            return [i for i in get(topic) if i.node_name == node]

        self.wait_for(lambda: find(), 20.0, f"the {direction} of {node} on {topic}")
        return str(find()[0].topic_type_hash)

    def test_get_type_description_equals_rclpys_own_service(self):
        """The node's `~/get_type_description` for each nosecap_msgs type, with the hash rclpy
        gives, against what rcl's own type description service serves for the same type."""
        import nosecap_msgs.msg as m
        from type_description_interfaces.srv import GetTypeDescription

        theirs = self.node.create_client(GetTypeDescription, "/nosecap/get_type_description")
        mine = self.node.create_client(GetTypeDescription, "/jazzy_suite/get_type_description")
        self.wait_for(lambda: theirs.service_is_ready() and mine.service_is_ready(), 20.0, "both services")
        for name in ["BoosterState", "SeparationCommand", "CapState", "ClearanceStatus", "ContactEvent"]:
            with self.subTest(type=name):
                cls = getattr(m, name)
                probe = self.node.create_publisher(cls, f"/jazzy_suite/td_{name}", 1)
                h = self.endpoint_hash(probe.topic_name, "publisher", node="jazzy_suite")
                req = GetTypeDescription.Request(
                    type_name=f"nosecap_msgs/msg/{name}", type_hash=h, include_type_sources=True
                )
                a = self.result_of(theirs.call_async(req), 10.0, f"the node's description of {name}")
                b = self.result_of(mine.call_async(req), 10.0, f"rcl's description of {name}")
                self.node.destroy_publisher(probe)
                self.assertTrue(a.successful, a.failure_reason)
                self.assertTrue(b.successful, b.failure_reason)
                self.assertEqual(rihs01(a.type_description), h)
                self.assertEqual(a.type_description, b.type_description)
                self.assertIn(f"nosecap_msgs/msg/{name}", [s.type_name for s in a.type_sources])
        bad = GetTypeDescription.Request(
            type_name="nosecap_msgs/msg/CapState", type_hash="RIHS01_" + "0" * 64, include_type_sources=False
        )
        r = self.result_of(theirs.call_async(bad), 10.0, "a wrong hash's answer")
        self.assertFalse(r.successful)
        self.assertTrue(r.failure_reason, "a refusal says why")

    def test_diagnostics(self):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

        sub, got = self.collect(DiagnosticArray, "/diagnostics", self.qos(depth=1))
        self.wait_for(lambda: got, 10.0, "a /diagnostics array")
        self.node.destroy_subscription(sub)
        ours = [s for s in got[-1].status if "nosecap" in s.name]
        self.assertTrue(ours, [s.name for s in got[-1].status])
        self.assertEqual(ours[0].level, DiagnosticStatus.OK, ours[0].message)

    def test_late_markers_static_subscriber(self):
        """A subscriber that joins long after the node started (as RViz opened later) still gets
        the one latched MarkerArray: the pack and the cap's mated outline, in `booster`."""
        from visualization_msgs.msg import Marker, MarkerArray

        self.spin_until(lambda: False, 1.0)
        sub, got = self.collect(MarkerArray, "/markers_static", self.qos(transient_local=True, depth=1))
        self.wait_for(lambda: got, 10.0, "the latched markers_static")
        self.node.destroy_subscription(sub)
        ns = {mk.ns for mk in got[0].markers}
        self.assertEqual(ns, {"pack", "cap_mated"})
        for mk in got[0].markers:
            self.assertEqual(mk.header.frame_id, "booster")
            self.assertEqual(mk.action, Marker.ADD)
            self.assertGreater(len(mk.points), 2)


if __name__ == "__main__":
    unittest.main()

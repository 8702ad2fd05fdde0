"""What the rclpy suite shares: the node under test as a process, an rclpy node to talk to it,
run 0464's inputs read from the committed case files, and `nosecap simulate` as the truth the
node's numbers are checked against.

The node is `$NOSECAP_BIN` (`.ci/jazzy.sh test` sets it to the colcon install's
`lib/nosecap/nosecap`); the message types are the colcon-built `nosecap_msgs` and the Jazzy
wheels' own. Every test class starts its own node on a domain of its own; the DDS traffic stays on
loopback: run the suite inside a private network namespace (.ci/test does), or the DDS classes
skip, visibly.
"""

import json
import math
import os
import signal
import subprocess
import time
import tomllib
import unittest

from rihs01 import rihs01  # noqa: F401 (re-exported for the tests)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = os.path.join(ROOT, "config", "cases")

# Each class takes the next domain id (well inside rmw_fastrtps's 0..232).
_next_domain = [120]


def nosecap_bin():
    return os.environ.get("NOSECAP_BIN", "")


def only_loopback():
    """True inside a private network namespace whose only interface is `lo`."""
    with open("/proc/net/dev", encoding="utf-8") as f:
        names = [line.split(":")[0].strip() for line in f.readlines()[2:]]
    return names == ["lo"]


def skip_reason():
    """Why the DDS tests cannot run here, or None."""
    if not nosecap_bin() or not os.access(nosecap_bin(), os.X_OK):
        return "NOSECAP_BIN names no executable (run through .ci/jazzy.sh test)"
    if not only_loopback():
        return "not inside a private network namespace (unshare -n; see .ci/jazzy.sh)"
    try:
        import rclpy  # noqa: F401
        import nosecap_msgs.msg  # noqa: F401
    except ImportError as e:
        return f"rclpy or nosecap_msgs not importable ({e}): source the colcon install"
    return None


def case(name):
    """A committed case file (config/cases/<name>.toml)."""
    with open(os.path.join(CASES, name + ".toml"), "rb") as f:
        return tomllib.load(f)


def simulate(name):
    """`nosecap simulate --case <name> --format json`: the same engine without the node."""
    out = subprocess.run(
        [nosecap_bin(), "simulate", "--case", os.path.join(CASES, name + ".toml"), "--format", "json"],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


def stamp_ns(stamp):
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def to_stamp(ns):
    from builtin_interfaces.msg import Time

    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def booster_state(case_name, ns):
    """The case's booster state as a `nosecap_msgs/BoosterState` (SI, radians)."""
    from nosecap_msgs.msg import BoosterState

    c = case(case_name)
    cond, atm = c["conditions"], c["atmosphere"]
    m = BoosterState()
    m.header.stamp = to_stamp(ns)
    m.header.frame_id = "srb"
    m.altitude = 0.0
    m.dynamic_pressure = cond["dynamic_pressure_pa"]
    m.angle_of_attack = math.radians(cond["angle_of_attack_deg"])
    m.flight_path_angle = math.radians(cond["flight_path_angle_deg"])
    m.pitch_rate = math.radians(cond["pitch_rate_deg_s"])
    m.air_density = atm["air_density_kg_m3"]
    m.gravity = atm["gravity_mps2"]
    return m


def command_fields(case_name):
    """id-less fields of the case's separation: (delta_v, free_flight)."""
    c = case(case_name)
    return c["conditions"]["delta_v_mps"], c["aero_mode"] == "free_flight"


class NodeProcess:
    """`nosecap node --ros-args ARGS` on a domain, stopped with SIGTERM (it must exit 0)."""

    def __init__(self, domain, ros_args):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        self.log_path = os.path.join(
            os.environ.get("JAZZY_LOG_DIR", "/tmp"), f"jazzy-node-{domain}.log"
        )
        self.log = open(self.log_path, "w", encoding="utf-8")
        self.proc = subprocess.Popen(
            [nosecap_bin(), "node", "--ros-args", *ros_args],
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            code = self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            code = "killed after 15 s"
        self.log.close()
        return code

    def text(self):
        with open(self.log_path, encoding="utf-8", errors="replace") as f:
            return f.read()


class NodeCase(unittest.TestCase):
    """A test class with one node process (ROS_ARGS) and one rclpy node (`jazzy_suite`)."""

    ROS_ARGS = []

    @classmethod
    def setUpClass(cls):
        reason = skip_reason()
        if reason:
            raise unittest.SkipTest(reason)
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        cls.domain = _next_domain[0]
        _next_domain[0] += 1
        cls.context = rclpy.Context()
        rclpy.init(context=cls.context, domain_id=cls.domain)
        cls.node = rclpy.create_node("jazzy_suite", context=cls.context)
        cls.executor = SingleThreadedExecutor(context=cls.context)
        cls.executor.add_node(cls.node)
        cls.nosecap = NodeProcess(cls.domain, cls.ROS_ARGS)
        cls.addClassCleanup(cls._teardown)
        ok = cls.spin_until(
            lambda: ("nosecap", "/") in cls.node.get_node_names_and_namespaces(), 30.0
        )
        if not ok:
            raise AssertionError(f"rclpy never saw node /nosecap; its log:\n{cls.nosecap.text()}")

    @classmethod
    def _teardown(cls):
        code = cls.nosecap.stop()
        cls.executor.shutdown()
        cls.node.destroy_node()
        cls.context.try_shutdown()
        if code != 0:
            raise AssertionError(f"the node exited {code} on SIGTERM; its log:\n{cls.nosecap.text()}")

    @classmethod
    def spin_until(cls, pred, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            cls.executor.spin_once(timeout_sec=0.02)
        return bool(pred())

    def wait_for(self, pred, timeout, what):
        if not self.spin_until(pred, timeout):
            self.fail(f"{what} not within {timeout} s; the node's log:\n{self.nosecap.text()[-4000:]}")

    def result_of(self, future, timeout, what):
        self.wait_for(future.done, timeout, what)
        return future.result()

    def wait_matched(self, endpoint, timeout=20.0, what="a match"):
        """A publisher or subscription matched with the node's endpoint."""
        get = getattr(endpoint, "get_subscription_count", None)
        count = get if get else endpoint.get_publisher_count
        self.wait_for(lambda: count() > 0, timeout, f"{what} ({endpoint.topic_name})")

    @staticmethod
    def qos(reliable=True, transient_local=False, depth=10):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE,
        )

    def collect(self, msg_type, topic, qos):
        """A subscription that keeps every message in a list."""
        got = []
        sub = self.node.create_subscription(msg_type, topic, got.append, qos)
        return sub, got

#!/usr/bin/env python3
"""The peer users would write instead of the node, timed from the same rclpy client: part of
benches/node_latency.sh (which runs it inside the private network namespace, with ROS 2 Jazzy's
wheels and the colcon-built nosecap_msgs through .ci/jazzy.sh env).

    client [--runs N]   start `$NOSECAP_BIN node` (time_scale 0) and an rclpy relay (this script,
                        `relay`), then from one rclpy client, interleaved run by run:
                        - the node: SeparationCommand -> its first cap_pose;
                        - the relay: SeparationCommand on /relay_in -> the same message back
                          on /relay_out (the node's reader and writer QoS);
                        print both as rows of node_latency's table, and their ratio.
    relay               an rclpy node that republishes /relay_in on /relay_out, nothing else.

Both round trips cross the same rclpy client (rclpy's executor, rmw_fastrtps_cpp); what differs is
the peer: the node (ros2-client/RustDDS, one integration step before the first pose) or rclpy.
"""

import argparse
import os
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "jazzy"))

from support import NodeCase  # noqa: E402 (tests/jazzy, put on the path above)

DOMAIN = 78

# The same QoS profiles the rclpy suite uses.
qos = NodeCase.qos


def relay():
    from nosecap_msgs.msg import SeparationCommand

    rclpy.init(domain_id=DOMAIN)
    node = rclpy.create_node("rclpy_relay")
    out = node.create_publisher(SeparationCommand, "/relay_out", qos())
    node.create_subscription(SeparationCommand, "/relay_in", out.publish, qos())
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    rclpy.spin(node)


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(round((len(v) - 1) * q)))]


def row(label, v):
    if not v:
        print(f"| {label} | - | - | - | 0 |")
        return
    print(f"| {label} | {pct(v, 0.5):.0f} us | {pct(v, 0.99):.0f} us | {max(v):.0f} us | {len(v)} |")


def client(runs):
    from geometry_msgs.msg import PoseStamped
    from nosecap_msgs.msg import BoosterState, ClearanceStatus, SeparationCommand
    from support import booster_state, command_fields

    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN))
    procs = [
        subprocess.Popen(
            [os.environ["NOSECAP_BIN"], "node", "--ros-args", "-p", "time_scale:=0.0"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        ),
        subprocess.Popen([sys.executable, os.path.abspath(__file__), "relay"], env=env),
    ]
    try:
        rclpy.init(domain_id=DOMAIN)
        node = rclpy.create_node("rclpy_bench_client")
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        booster = node.create_publisher(BoosterState, "/booster_state", qos(reliable=False))
        command = node.create_publisher(SeparationCommand, "/separation_command", qos())
        relay_in = node.create_publisher(SeparationCommand, "/relay_in", qos())
        first_pose = {}
        finished = set()
        relayed = {}
        pending = {"node": None}

        def on_pose(_msg):
            cid = pending["node"]
            if cid is not None and cid not in first_pose:
                first_pose[cid] = time.perf_counter_ns()

        def on_status(s):
            if s.phase in (ClearanceStatus.CLEARED, ClearanceStatus.CONTACT, ClearanceStatus.REJECTED):
                finished.add(s.command_id)

        def on_relay(m):
            relayed.setdefault(m.id, time.perf_counter_ns())

        node.create_subscription(PoseStamped, "/cap_pose", on_pose, qos(depth=100))
        node.create_subscription(ClearanceStatus, "/clearance_status", on_status, qos(transient_local=True, depth=10))
        node.create_subscription(SeparationCommand, "/relay_out", on_relay, qos())

        def spin_until(pred, timeout):
            end = time.monotonic() + timeout
            while time.monotonic() < end and not pred():
                ex.spin_once(timeout_sec=0.001)
            return pred()

        ok = spin_until(
            lambda: booster.get_subscription_count() and command.get_subscription_count()
            and relay_in.get_subscription_count() and node.count_publishers("/relay_out") > 0,
            30.0,
        )
        if not ok:
            raise SystemExit("rclpy_relay: the node or the relay never matched")
        for _ in range(5):
            booster.publish(booster_state("run0464_sled", time.time_ns()))
            spin_until(lambda: False, 0.02)
        dv, free_flight = command_fields("run0464_sled")
        node_us, relay_us = [], []
        for i in range(1, runs + 1):
            # The node: command i -> its first cap_pose; then wait for the run's end.
            cmd = SeparationCommand(id=i, delta_v=dv, free_flight=free_flight, duration=0.0)
            pending["node"] = i
            t = time.perf_counter_ns()
            command.publish(cmd)
            if spin_until(lambda: i in first_pose, 5.0):
                node_us.append((first_pose[i] - t) / 1e3)
            spin_until(lambda: i in finished, 5.0)
            pending["node"] = None
            spin_until(lambda: False, 0.005)
            # The rclpy relay: the same message type, the same client.
            m = SeparationCommand(id=i, delta_v=dv, free_flight=free_flight, duration=0.0)
            t = time.perf_counter_ns()
            relay_in.publish(m)
            if spin_until(lambda: i in relayed, 5.0):
                relay_us.append((relayed[i] - t) / 1e3)
            spin_until(lambda: False, 0.005)
        row("rclpy client: node command -> first cap_pose (time_scale 0)", node_us)
        row("rclpy client: rclpy relay round trip (SeparationCommand)", relay_us)
        if node_us and relay_us:
            print()
            print(
                f"ratio node / rclpy relay: p50 {pct(node_us, 0.5) / pct(relay_us, 0.5):.2f}, "
                f"p99 {pct(node_us, 0.99) / pct(relay_us, 0.99):.2f} ({len(node_us)} and {len(relay_us)} runs)"
            )
        node.destroy_node()
        rclpy.try_shutdown()
    finally:
        for p in procs:
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["client", "relay"])
    ap.add_argument("--runs", type=int, default=int(os.environ.get("NODE_BENCH_RUNS", "200")))
    a = ap.parse_args()
    if a.mode == "relay":
        relay()
    else:
        client(a.runs)
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main()

"""examples/recovery_sequence.py for both run 0464 cases against a managed node: the branch it
takes (drogue deploy on CLEARED, abort on CONTACT) is the one `nosecap simulate` gives for the
same case file, what it prints walks the sequence in order, and the branch's topic carries it."""

import os
import subprocess
import sys
import time
import unittest

from support import ROOT, NodeProcess, simulate, skip_reason

EXAMPLE = os.path.join(ROOT, "examples", "recovery_sequence.py")
CASES = {"sled": "run0464_sled", "afterbody": "run0464_proximity"}
_domain = [150]


class RecoverySequence(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        reason = skip_reason()
        if reason:
            raise unittest.SkipTest(reason)

    def run_example(self, case):
        import rclpy
        import rclpy.executors
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from std_msgs.msg import Bool, String

        domain = _domain[0]
        _domain[0] += 1
        node = NodeProcess(domain, ["-p", "managed:=true", "-p", "use_sim_time:=true"])
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        watcher = rclpy.create_node("example_watcher", context=ctx)
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(watcher)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        got = {"drogue_deploy": [], "recovery_abort": []}
        watcher.create_subscription(Bool, "/drogue_deploy", got["drogue_deploy"].append, latched)
        watcher.create_subscription(String, "/recovery_abort", got["recovery_abort"].append, latched)
        try:
            # The watcher spins while the example runs, as a later stage of the sequence would.
            proc = subprocess.Popen(
                # linger: the example keeps running 4 s after the branch (Fast DDS's discovery of
                # this watcher may wait for its next announcement, 3 s).
                [sys.executable, EXAMPLE, "--ros-args", "-p", f"case:={case}", "-p", "linger:=4.0"],
                env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
            end = time.monotonic() + 120.0
            while proc.poll() is None and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            if proc.poll() is None:
                proc.kill()
            stdout = proc.communicate()[0]
            print(f"\n--- recovery_sequence.py case:={case}\n{stdout}", end="")
            self.assertEqual(proc.returncode, 0, stdout + node.text()[-3000:])
            end = time.monotonic() + 5.0
            while not (got["drogue_deploy"] or got["recovery_abort"]) and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            return stdout.splitlines(), got
        finally:
            executor.shutdown()
            watcher.destroy_node()
            ctx.try_shutdown()
            code = node.stop()
            self.assertEqual(code, 0, node.text()[-3000:])

    def check(self, case):
        want = simulate(CASES[case])["outcome"]
        lines, got = self.run_example(case)
        branch = {"cleared": "drogue_deploy", "contact": "abort"}[want]
        self.assertEqual(lines[-1], f"branch: {branch}")
        order = ["is unconfigured", "configure -> ok", "activate -> ok, /nosecap is active", "baroswitch:",
                 "goal accepted", "CLEARED" if want == "cleared" else "CONTACT",
                 "drogue deploy" if want == "cleared" else "ABORT"]
        at = 0
        for needle in order:
            idx = next((i for i in range(at, len(lines)) if needle in lines[i]), None)
            self.assertIsNotNone(idx, f"'{needle}' after line {at}: {lines}")
            at = idx
        if want == "cleared":
            self.assertEqual([m.data for m in got["drogue_deploy"]], [True])
            self.assertEqual(got["recovery_abort"], [])
        else:
            self.assertEqual(got["drogue_deploy"], [])
            self.assertEqual(len(got["recovery_abort"]), 1)

    def test_sled_case(self):
        self.check("sled")

    def test_afterbody_case(self):
        self.check("afterbody")


if __name__ == "__main__":
    unittest.main()

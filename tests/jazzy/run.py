#!/usr/bin/env python3
"""Run the rclpy suite (tests/jazzy/test_*.py, unittest) and end with the line
`N passed, N failed, N skipped` that .ci/test counts, one per test method (a method with
failing subtests counts as one failure).

    .ci/jazzy.sh test tests/jazzy/run.py [-k PATTERN]    (inside the tests' network namespace)

When the suite cannot run here (no rclpy, no nosecap_msgs, no NOSECAP_BIN, not in a network
namespace) every test is listed as SKIPPED with the reason; under CI=true that is a failure.
"""

import argparse
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import support  # noqa: E402


def tests_of(suite):
    for t in suite:
        if isinstance(t, unittest.TestSuite):
            yield from tests_of(t)
        else:
            yield t


class Counting(unittest.TextTestResult):
    """Per test method: passed, failed (a failure, an error or a failing subtest), skipped."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.outcome = {}

    def mark(self, test, what):
        key = test.id() if isinstance(test, unittest.TestCase) else str(test)
        if self.outcome.get(key) != "failed":
            self.outcome[key] = what

    def addSuccess(self, test):
        super().addSuccess(test)
        self.mark(test, "passed")

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self.mark(test, "failed")

    def addError(self, test, err):
        super().addError(test, err)
        self.mark(test, "failed")

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self.mark(test, "skipped")

    def addSubTest(self, test, subtest, err):
        super().addSubTest(test, subtest, err)
        if err is not None:
            self.outcome[test.id()] = "failed"

    def addExpectedFailure(self, test, err):
        super().addExpectedFailure(test, err)
        self.mark(test, "failed")

    def addUnexpectedSuccess(self, test):
        super().addUnexpectedSuccess(test)
        self.mark(test, "failed")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-k", action="append", default=[], help="run only tests whose id contains this")
    args = ap.parse_args()
    loader = unittest.TestLoader()
    if args.k:
        loader.testNamePatterns = [f"*{k}*" for k in args.k]
    suite = loader.discover(HERE, pattern="test_*.py", top_level_dir=HERE)
    tests = list(tests_of(suite))
    if not tests:
        print("no tests found")
        print("0 passed, 1 failed")
        return 1
    reason = support.skip_reason()
    if reason:
        for t in tests:
            print(f"{t.id()} ... SKIPPED: {reason}")
        failed = 1 if os.environ.get("CI") == "true" else 0
        if failed:
            print("CI=true: the rclpy suite must run in CI")
        print(f"0 passed, {failed} failed, {len(tests)} skipped")
        return failed
    runner = unittest.TextTestRunner(verbosity=2, resultclass=Counting, stream=sys.stdout)
    result = runner.run(suite)
    # A class whose setUpClass failed or skipped: its methods never ran; count them so.
    for t in tests:
        if t.id() not in result.outcome:
            cls = t.id().rsplit(".", 1)[0]
            holders = [v for k, v in result.outcome.items() if cls.rsplit(".", 1)[-1] in k and "setUpClass" in k]
            result.outcome[t.id()] = holders[0] if holders else "failed"
    for k in [k for k in result.outcome if "setUpClass" in k or "tearDownClass" in k]:
        # A failing class teardown (the node did not exit 0 on SIGTERM) fails its class once.
        if result.outcome[k] != "failed" or "tearDownClass" not in k:
            del result.outcome[k]
    counts = {w: sum(1 for v in result.outcome.values() if v == w) for w in ("passed", "failed", "skipped")}
    print(f"{counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped")
    return 1 if counts["failed"] else 0


if __name__ == "__main__":
    sys.stdout.flush()
    code = main()
    sys.stdout.flush()
    os._exit(code)

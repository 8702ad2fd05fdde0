#!/usr/bin/env python3
"""Garbage on the node's subscribed topics from a foreign DDS writer (Eclipse Cyclone DDS, PyPI
`cyclonedds`) that uses the ROS 2 DDS type names of the node's inputs but other layouts.

With no arguments (as .ci/test runs every tests/peers/*.py) it starts `$NOSECAP_BIN node` (or
`nosecap` on PATH) on loopback, and for each of `rt/booster_state` and `rt/separation_command`
(the DDS names of /booster_state and /separation_command) writes, from a Cyclone participant per
layout, samples whose DDS type name is `nosecap_msgs::msg::dds_::BoosterState_` or
`..::SeparationCommand_` but whose layout is not:

- octets:   `sequence<octet>` of random length and content (random bytes after a count);
- short:    one `int32` (the message ends inside the header);
- string:   one random `string` (the header's stamp reads the string's length);
- huge:     a valid stamp and then a string length of 0xFFFFFFF0 (must fail fast, not allocate);
- mixed:    the real field list with the types shuffled (float64 where uint32 is, ...).

(A writer offering only XCDR2 is not matched at all: the QoS data representations are
incompatible, so that garbage never reaches the node.)

Then, with the garbage still flowing, it sends run 0464 (real types) and requires the answer
(CLEARED for the sled), and checks the node's log: every garbage topic logged as "dropped an
undecodable message", no panic, the node still running, and it exits 0 on SIGTERM.

Traffic stays on loopback: CYCLONEDDS_URI names only `lo` (set by cyclonedds_peer.py, imported
for the types built from msg/) and the node runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST;
run it inside a private network namespace (`unshare -n`, as .ci/test does).

    garbage_dds.py [--domain N] [--count N]     exit 0 when every check passes
"""

import argparse
import os
import random
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cyclonedds_peer as peer  # noqa: E402  (sets the loopback-only CYCLONEDDS_URI first)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import make_idl_struct, types  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

INPUTS = {
    "booster_state": "BoosterState",
    "separation_command": "SeparationCommand",
}


def writer_qos(topic):
    policies = [
        Policy.Reliability.Reliable(duration(seconds=1))
        if topic == "separation_command"
        else Policy.Reliability.BestEffort,
        Policy.Durability.Volatile,
        Policy.History.KeepLast(100),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    ]
    return Qos(*policies)


def layouts(type_name, rng):
    """(name, IDL class, sample factory) for each garbage layout of DDS type `type_name`."""
    dds = f"nosecap_msgs::msg::dds_::{type_name}_"
    short = type_name + "_"
    Octets = make_idl_struct(short, dds, {"data": types.sequence[types.uint8]})
    Short = make_idl_struct(short, dds, {"sec": types.int32})
    Stringy = make_idl_struct(short, dds, {"text": str})
    Huge = make_idl_struct(short, dds, {"sec": types.int32, "nanosec": types.uint32, "length": types.uint32})
    Mixed = make_idl_struct(
        short,
        dds,
        {"a": types.float64, "b": str, "c": types.uint8, "d": types.float64, "e": types.int64, "f": str},
    )

    def text():
        alphabet = "abc\u00e9\u4e2d\U0001f680 \x00\x7f"
        return "".join(rng.choice(alphabet) for _ in range(rng.randrange(0, 200)))

    return [
        ("octets", Octets, lambda: Octets(data=[rng.randrange(256) for _ in range(rng.randrange(0, 300))])),
        ("short", Short, lambda: Short(sec=rng.randrange(-(2**31), 2**31))),
        ("string", Stringy, lambda: Stringy(text=text())),
        ("huge", Huge, lambda: Huge(sec=1, nanosec=2, length=0xFFFFFFF0)),
        (
            "mixed",
            Mixed,
            lambda: Mixed(
                a=rng.uniform(-1e300, 1e300), b=text(), c=rng.randrange(256), d=float("nan"), e=rng.randrange(-(2**63), 2**63), f=text()
            ),
        ),
    ]


def run_node(domain, log):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen(
        [peer.nosecap_bin(), "node", "--ros-args", "-p", "time_scale:=0.0", "--log-level", "debug"],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        text=True,
    )


def selftest(domain, count):
    if not peer.only_loopback() and os.environ.get("CI") != "true":
        print("SKIPPED: run inside a private network namespace (unshare -n) or with CI=true")
        return 0
    failures = []

    def check(name, ok, detail=""):
        print(("ok   " if ok else "FAIL ") + name + ("" if ok else f": {detail}"))
        if not ok:
            failures.append(name)

    rng = random.Random(20240613)
    log = tempfile.NamedTemporaryFile("w+", prefix="nosecap-garbage-", suffix=".log", delete=False)
    node = run_node(domain, log)
    sent = {}
    try:
        # One participant per garbage layout: Cyclone keeps one definition per type name.
        writers = []
        for topic, type_name in INPUTS.items():
            for name, cls, make in layouts(type_name, rng):
                dp = DomainParticipant(domain)
                w = DataWriter(dp, Topic(dp, f"rt/{topic}", cls), writer_qos(topic))
                writers.append((topic, name, dp, w, make))
        for topic, name, _, w, _ in writers:
            peer.wait_matched(w, f"{name} garbage on rt/{topic}")
        # The garbage, interleaved, `count` samples per layout and topic.
        for _ in range(count):
            for topic, name, _, w, make in writers:
                w.write(make())
                sent[(topic, name)] = sent.get((topic, name), 0) + 1
        # A garbage sample that happens to be well-formed CDR of the type is a message: a
        # BoosterState latched from the `mixed` layout (NaN where altitude is) makes the next
        # command REJECTED, naming the field.
        dp = DomainParticipant(domain)
        bw, cw, sr = peer.endpoints(dp, "")
        peer.wait_matched(bw, "booster_state")
        peer.wait_matched(cw, "separation_command")
        mixed_booster = [(w, make) for topic, name, _, w, make in writers if (topic, name) == ("booster_state", "mixed")]
        for _ in range(5):
            for w, make in mixed_booster:
                w.write(make())
            time.sleep(0.02)
        cw.write(peer.command(time.time_ns(), 76, True))
        rejected = peer.wait_final(sr, 76)
        check(
            "a command after a well-formed garbage BoosterState is REJECTED naming the field",
            int(rejected.phase) == 4 and rejected.detail.startswith("booster_state."),
            peer.status_dict(rejected),
        )
        # The node keeps serving: run 0464 with real types while the undecodable garbage flows.
        undecodable = [(w, make) for topic, name, _, w, make in writers if (topic, name) != ("booster_state", "mixed")]
        for _ in range(5):
            bw.write(peer.booster_0464(time.time_ns()))
            for w, make in undecodable:
                w.write(make())
            time.sleep(0.02)
        cw.write(peer.command(time.time_ns(), 77, True))
        for w, make in undecodable:
            w.write(make())
        final = peer.wait_final(sr, 77)
        check("a good command after the garbage is answered CLEARED", int(final.phase) == 2, peer.status_dict(final))
        time.sleep(0.5)
        check("the node is still running", node.poll() is None, f"exit {node.returncode}")
    finally:
        node.terminate()
        try:
            code = node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()
            code = "killed after 10 s"
        check("the node exits 0 on SIGTERM", code == 0, code)
    log.flush()
    log.seek(0)
    text = log.read()
    check("no panic", "panicked" not in text, text[-2000:])
    for topic in INPUTS:
        drops = [int(n) for n in re.findall(rf"dropped an undecodable message on /{topic} \((\d+) so far\)", text)]
        check(
            f"garbage on /{topic} is logged and dropped",
            bool(drops),
            f"no drop logged; log tail: {text[-1500:]}",
        )
        total = sum(v for (t, _), v in sent.items() if t == topic)
        print(f"     /{topic}: {total} garbage samples sent, the log counts at least {max(drops or [0])} dropped")
    started = re.findall(r"separation (\d+) started:", text)
    check("the good command was the only separation", started == ["77"], started)
    decoded = re.findall(r"REJECTED separation_command id (\d+): (.*)", text)
    print(f"     garbage commands that decoded (and were REJECTED with a reason): {len(decoded) - 1}")
    if failures:
        print(f"node log: {log.name}")
        print(f"{len(failures)} failed")
    else:
        os.unlink(log.name)
        print("all passed")
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--domain", type=int, default=73)
    ap.add_argument("--count", type=int, default=300)
    args = ap.parse_args()
    sys.stdout.flush()
    code = selftest(args.domain, args.count)
    sys.stdout.flush()
    os._exit(code)


if __name__ == "__main__":
    main()

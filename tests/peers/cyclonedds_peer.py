#!/usr/bin/env python3
"""A foreign DDS peer for the nosecap node: Eclipse Cyclone DDS (PyPI `cyclonedds`), as a Jazzy
user's tools would talk to it.

The IDL types are built at run time from the ROS interface definitions: msg/msg/*.msg (the
nosecap_msgs package) and src/msgs/defs/<pkg>/msg/*.msg (the standard Jazzy messages), with the
ROS 2 DDS naming (`pkg::msg::dds_::Type_`, topics `rt/<name>`). Traffic stays on loopback: run
it with CYCLONEDDS_URI naming only `lo` (the Rust test does) inside a private network namespace.

With no arguments (as .ci/test runs every tests/peers/*.py) it checks the node end to end by
itself: it starts `$NOSECAP_BIN node` (or `nosecap` on PATH) on loopback, runs the scenarios
`run` (sled and afterbody) and `clock` against it, and compares the outcomes with
`nosecap simulate --format json` on the same case files; exit 0 when all agree.

Scenarios (each prints one JSON object on stdout and exits 0, or prints the failure and exits 1):
  run --id N [--free-flight]   publish run 0464's BoosterState and a SeparationCommand, wait for
                               the final ClearanceStatus of that id, print it.
  clock --id N                 publish /clock (rosgraph_msgs/Clock, best effort keep last 1, as
                               `ros2 bag play --clock`), then a command, advance the clock step by
                               step and print the final status (the node must run with
                               use_sim_time).
  graph [--seconds S]          every endpoint the other participants announce (topic, type,
                               USER_DATA), from the builtin DCPSPublication/DCPSSubscription.
  introspect [--node /nosecap] ~/get_type_description for every nosecap_msgs type (the hash
                               recomputed from the served description), a wrong hash refused,
                               ~/describe_parameters, and one /diagnostics array.
  action --id N [--node /nosecap]
                               the ~/separate action as an rclpy ActionClient drives it (rmw
                               naming: rq/<node>/separate/_action/send_goalRequest, ...): goal N
                               accepted, goal N+1 sent while N runs rejected (and its REJECTED
                               status published), feedback and result of N; goal N+2 canceled
                               after its first feedback (cancel accepted, result CANCELED, final
                               ClearanceStatus CANCELED). Run the node with a time_scale that
                               makes a run last about a second.
  lifecycle --id N [--framing plain|cyclone] [--bad-vehicle]
                               a managed node's whole lifecycle walk (see scenario_lifecycle),
                               every service call framed as rmw_fastrtps_cpp (plain) or
                               rmw_cyclonedds_cpp (cyclone) frames it.
  services [--framing plain|cyclone]
                               every parameter service and ~/get_type_description, framed as
                               the rmw's client frames them.
  roundtrip --count N          Cyclone-to-Cyclone round trip on loopback (for the benchmark):
                               ping/pong of a BoosterState, print latency percentiles.
"""

import argparse
import json
import subprocess
import math
import os
import re
import struct
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "jazzy"))
from rihs01 import rihs01  # noqa: E402 (the hash the rclpy suite computes too)

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import make_idl_struct, types
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Cyclone DDS on the loopback interface only, with 127.0.0.1 as a discovery peer. Set before the
# first participant is created (Cyclone reads it then); an explicit CYCLONEDDS_URI wins.
LOOPBACK_URI = (
    '<CycloneDDS><Domain id="any"><General><Interfaces>'
    '<NetworkInterface name="lo" multicast="true"/></Interfaces></General><Discovery>'
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
    '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
)
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_URI)

PRIMITIVES = {
    "bool": bool,
    "byte": types.byte,
    "char": types.char,
    "float32": types.float32,
    "float64": types.float64,
    "int8": types.int8,
    "uint8": types.uint8,
    "int16": types.int16,
    "uint16": types.uint16,
    "int32": types.int32,
    "uint32": types.uint32,
    "int64": types.int64,
    "uint64": types.uint64,
    "string": str,
}


def msg_path(pkg, name):
    if pkg == "nosecap_msgs":
        return os.path.join(ROOT, "msg", "msg", name + ".msg")
    return os.path.join(ROOT, "src", "msgs", "defs", pkg, "msg", name + ".msg")


class Types:
    """IDL structs built from .msg files, by ROS name `pkg/Type`."""

    def __init__(self):
        self.cache = {}

    def get(self, pkg, name):
        key = pkg + "/" + name
        if key in self.cache:
            return self.cache[key]
        with open(msg_path(pkg, name), encoding="utf-8") as f:
            cls = self.struct(pkg, name, f"{pkg}::msg::dds_::{name}_", f.read())
        self.cache[key] = cls
        return cls

    def srv(self, pkg, name, header=False):
        """The request and response structs of `pkg/srv/name`; with `header`, as
        rmw_cyclonedds_cpp serializes them: its request header `cdds_request_header_t`
        (uint64 guid, int64 seq) ahead of the fields."""
        path = os.path.join(ROOT, "src", "msgs", "defs", pkg, "srv", name + ".srv")
        with open(path, encoding="utf-8") as f:
            request, response = re.split(r"^---\s*$", f.read(), maxsplit=1, flags=re.M)
        return tuple(
            self.struct(pkg, f"{name}_{part}", f"{pkg}::srv::dds_::{name}_{part}_", text, header)
            for part, text in (("Request", request), ("Response", response))
        )

    def struct(self, pkg, name, dds_name, text, header=False):
        fields = {"header_guid": types.uint64, "header_seq": types.int64} if header else {}
        for raw in text.splitlines():
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            ftype, fname = parts[0], parts[1]
            if "=" in fname or (len(parts) > 2 and parts[2].startswith("=")):
                continue  # a constant
            fname = fname.split("=")[0]
            fields[fname] = self.field_type(pkg, ftype)
        if len(fields) == (2 if header else 0):
            # rosidl gives an empty structure one uint8 member.
            fields["structure_needs_at_least_one_member"] = types.uint8
        return make_idl_struct(name + ("_h_" if header else "_"), dds_name, fields)

    def field_type(self, pkg, ftype):
        m = re.fullmatch(r"([\w/]+?)(<=\d+)?(\[(<=)?(\d*)\])?", ftype)
        if not m:
            raise ValueError(f"cannot read field type {ftype}")
        base, bound, arr, arr_bounded, arr_len = m.groups()
        if base in PRIMITIVES:
            t = PRIMITIVES[base]
            if base == "string" and bound:
                t = types.bounded_str[int(bound[2:])]
        else:
            if "/" in base:
                p, n = base.split("/")[0], base.split("/")[-1]
            elif base == "Header":
                p, n = "std_msgs", "Header"
            else:
                p, n = pkg, base
            t = self.get(p, n)
        if arr is not None:
            if arr_len and not arr_bounded:
                return types.array[t, int(arr_len)]
            if arr_len:
                return types.sequence[t, int(arr_len)]
            return types.sequence[t]
        return t


TYPES = Types()


def qos(reliable=True, transient_local=False, depth=10):
    policies = [
        Policy.Reliability.Reliable(duration(seconds=1))
        if reliable
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal if transient_local else Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        # Plain CDR (XCDR1), as the ROS 2 DDS rmws write it.
        Policy.DataRepresentation(use_cdrv0_representation=True),
    ]
    return Qos(*policies)


def wait_matched(writer, what, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if writer.get_publication_matched_status().current_count > 0:
            return
        time.sleep(0.01)
    raise SystemExit(f"FAIL: no subscriber matched {what} within {timeout} s")


def stamp(ns):
    Time = TYPES.get("builtin_interfaces", "Time")
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def header(ns, frame=""):
    Header = TYPES.get("std_msgs", "Header")
    return Header(stamp=stamp(ns), frame_id=frame)


def booster_0464(ns):
    BoosterState = TYPES.get("nosecap_msgs", "BoosterState")
    return BoosterState(
        header=header(ns, "srb"),
        altitude=0.0,
        dynamic_pressure=9576.051797,  # 200 lb/ft^2
        angle_of_attack=math.radians(80.0),
        flight_path_angle=0.0,
        pitch_rate=0.0,
        air_density=1.2255708292,  # 0.002378 slug/ft^3
        gravity=9.81456,  # 32.2 ft/s^2
    )


def command(ns, cid, free_flight):
    SeparationCommand = TYPES.get("nosecap_msgs", "SeparationCommand")
    return SeparationCommand(
        header=header(ns), id=cid, delta_v=23.1648, free_flight=free_flight, duration=0.0
    )


def bits(x):
    """The IEEE-754 bits of a float64 (JSON numbers are not read back exactly everywhere)."""
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def status_dict(s):
    return {
        "elapsed_bits": bits(s.elapsed),
        "min_clearance_bits": bits(s.min_clearance),
        "phase": int(s.phase),
        "command_id": int(s.command_id),
        "elapsed": s.elapsed,
        "clearance": s.clearance,
        "min_clearance": s.min_clearance,
        "axial_separation": s.axial_separation,
        "detail": s.detail,
        "stamp_ns": int(s.header.stamp.sec) * 1_000_000_000 + int(s.header.stamp.nanosec),
        "frame_id": s.header.frame_id,
    }


def wait_final(reader, cid, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for s in reader.take(N=100):
            if int(s.command_id) == cid and int(s.phase) in (2, 3, 4):
                return s
        time.sleep(0.005)
    raise SystemExit(f"FAIL: no final ClearanceStatus for command {cid} within {timeout} s")


def endpoints(dp, ns_prefix):
    BoosterState = TYPES.get("nosecap_msgs", "BoosterState")
    SeparationCommand = TYPES.get("nosecap_msgs", "SeparationCommand")
    ClearanceStatus = TYPES.get("nosecap_msgs", "ClearanceStatus")
    bw = DataWriter(dp, Topic(dp, f"rt{ns_prefix}/booster_state", BoosterState), qos(reliable=False))
    cw = DataWriter(dp, Topic(dp, f"rt{ns_prefix}/separation_command", SeparationCommand), qos())
    sr = DataReader(
        dp,
        Topic(dp, f"rt{ns_prefix}/clearance_status", ClearanceStatus),
        qos(transient_local=True, depth=100),
    )
    return bw, cw, sr


def scenario_run(args):
    dp = DomainParticipant(args.domain)
    bw, cw, sr = endpoints(dp, args.ns)
    wait_matched(bw, "booster_state")
    wait_matched(cw, "separation_command")
    for _ in range(5):
        bw.write(booster_0464(time.time_ns()))
        time.sleep(0.02)
    cw.write(command(time.time_ns(), args.id, args.free_flight))
    print(json.dumps(status_dict(wait_final(sr, args.id))))


def scenario_clock(args):
    dp = DomainParticipant(args.domain)
    Clock = TYPES.get("rosgraph_msgs", "Clock")
    clock_w = DataWriter(dp, Topic(dp, "rt/clock", Clock), qos(reliable=False, depth=1))
    bw, cw, sr = endpoints(dp, args.ns)
    wait_matched(clock_w, "/clock")
    wait_matched(bw, "booster_state")
    wait_matched(cw, "separation_command")
    t0 = 500_000_000_000
    step = 3_906_250
    for _ in range(5):
        clock_w.write(Clock(clock=stamp(t0)))
        time.sleep(0.02)
    for _ in range(5):
        bw.write(booster_0464(t0))
        time.sleep(0.02)
    cw.write(command(t0, args.id, True))
    time.sleep(0.2)
    # Advance the clock a step at a time, past the end of the run (41 steps).
    for k in range(1, 50):
        clock_w.write(Clock(clock=stamp(t0 + k * step)))
        time.sleep(0.01)
    s = wait_final(sr, args.id)
    out = status_dict(s)
    out["t0_ns"] = t0
    out["step_ns"] = step
    print(json.dumps(out))


def scenario_roundtrip(args):
    """Cyclone ping -> Cyclone pong -> ping, reliable, on loopback: the reference latency."""
    BoosterState = TYPES.get("nosecap_msgs", "BoosterState")
    dp_a = DomainParticipant(args.domain)
    dp_b = DomainParticipant(args.domain)
    ping_w = DataWriter(dp_a, Topic(dp_a, "rt/ping", BoosterState), qos())
    pong_r = DataReader(dp_a, Topic(dp_a, "rt/pong", BoosterState), qos())
    ping_r = DataReader(dp_b, Topic(dp_b, "rt/ping", BoosterState), qos())
    pong_w = DataWriter(dp_b, Topic(dp_b, "rt/pong", BoosterState), qos())
    wait_matched(ping_w, "ping")
    wait_matched(pong_w, "pong")
    stop = threading.Event()

    def echo():
        while not stop.is_set():
            for s in ping_r.take_iter(timeout=duration(milliseconds=100)):
                pong_w.write(s)

    t = threading.Thread(target=echo, daemon=True)
    t.start()
    lat = []
    for i in range(args.count):
        m = booster_0464(time.time_ns())
        m.altitude = float(i)
        t_send = time.perf_counter_ns()
        ping_w.write(m)
        got = None
        while got is None:
            for s in pong_r.take_iter(timeout=duration(seconds=2)):
                if s.altitude == float(i):
                    got = s
                    break
            else:
                if got is None:
                    break
        if got is None:
            continue
        lat.append((time.perf_counter_ns() - t_send) / 1e3)
        time.sleep(0.002)
    stop.set()
    lat.sort()

    def q(p):
        return lat[min(len(lat) - 1, int(round((len(lat) - 1) * p)))] if lat else None

    print(json.dumps({"samples": len(lat), "p50_us": q(0.5), "p99_us": q(0.99), "max_us": lat[-1] if lat else None}))


def user_data_of(sample):
    try:
        return bytes(sample.qos[Policy.Userdata].data).decode("utf-8", "replace")
    except (KeyError, AttributeError, TypeError):
        return ""


def scenario_graph(args):
    """Every endpoint another participant announces (SEDP), as the builtin topics give them."""
    from cyclonedds.builtin import (
        BuiltinDataReader,
        BuiltinTopicDcpsPublication,
        BuiltinTopicDcpsSubscription,
    )

    dp = DomainParticipant(args.domain)
    readers = [
        ("writer", BuiltinDataReader(dp, BuiltinTopicDcpsPublication)),
        ("reader", BuiltinDataReader(dp, BuiltinTopicDcpsSubscription)),
    ]
    own = str(dp.guid)
    seen = {}
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        for kind, r in readers:
            for e in r.take(N=256):
                if not hasattr(e, "topic_name") or str(e.participant_key) == own:
                    continue
                seen[str(e.key)] = {
                    "kind": kind,
                    "topic": e.topic_name,
                    "type": e.type_name,
                    "user_data": user_data_of(e),
                }
        time.sleep(0.05)
    print(json.dumps({"endpoints": sorted(seen.values(), key=lambda e: (e["topic"], e["kind"]))}))


def call(dp, node, service, pkg, srv, request_fields, want, timeout=20.0):
    """Call `node`/`service` (rmw's topic naming, plain request and response payloads); returns
    the first response for which `want(response)` holds."""
    Req, Resp = TYPES.srv(pkg, srv)
    rq = Topic(dp, f"rq{node}/{service}Request", Req)
    rr = Topic(dp, f"rr{node}/{service}Reply", Resp)
    reader = DataReader(dp, rr, qos=qos(depth=100))
    writer = DataWriter(dp, rq, qos=qos(depth=100))
    wait_matched(writer, f"{node}/{service}")
    end = time.monotonic() + 5.0
    while time.monotonic() < end and reader.get_subscription_matched_status().current_count == 0:
        time.sleep(0.01)
    for fields in request_fields:
        writer.write(Req(**fields))
    got = []
    end = time.monotonic() + timeout
    while time.monotonic() < end and len(got) < len(request_fields):
        for r in reader.take(N=64):
            if want(r):
                got.append(r)
        time.sleep(0.01)
    if len(got) < len(request_fields):
        raise SystemExit(f"FAIL: {len(got)} of {len(request_fields)} answers from {node}/{service}")
    return got


class Client:
    """A service client framed as an rmw frames its requests: `plain` (rmw_fastrtps_cpp's
    payload: the bare request; its identity is DDS's sample identity) or `cyclone`
    (rmw_cyclonedds_cpp, `rmw_send_request`: the request header `cdds_request_header_t` ahead of
    the request, `guid` the request writer's instance handle and `seq` a counter from 1; a reply
    is taken only when its header's guid is that handle, as `rmw_take_response` filters)."""

    def __init__(self, dp, node, service, pkg, srv, framing):
        self.framing = framing
        self.Req, self.Resp = TYPES.srv(pkg, srv, header=framing == "cyclone")
        self.name = f"{node}/{service}"
        self.reader = DataReader(dp, Topic(dp, f"rr{node}/{service}Reply", self.Resp), qos=qos(depth=100))
        self.writer = DataWriter(dp, Topic(dp, f"rq{node}/{service}Request", self.Req), qos=qos(depth=100))
        self.guid = int(self.writer.instance_handle) & 0xFFFFFFFFFFFFFFFF
        self.seq = 0
        wait_matched(self.writer, self.name)
        end = time.monotonic() + 5.0
        while time.monotonic() < end and self.reader.get_subscription_matched_status().current_count == 0:
            time.sleep(0.01)

    def __call__(self, timeout=20.0, **fields):
        self.seq += 1
        if self.framing == "cyclone":
            fields = dict(header_guid=self.guid, header_seq=self.seq, **fields)
        if not any(True for _ in fields) or list(fields) == ["header_guid", "header_seq"]:
            fields["structure_needs_at_least_one_member"] = 0
        self.writer.write(self.Req(**fields))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for r in self.reader.take(N=64):
                if self.framing == "cyclone":
                    if int(r.header_guid) != self.guid:
                        continue  # another client's reply
                    if int(r.header_seq) != self.seq:
                        raise SystemExit(f"FAIL: {self.name}: reply to seq {r.header_seq}, asked {self.seq}")
                return r
            time.sleep(0.005)
        raise SystemExit(f"FAIL: no reply from {self.name} ({self.framing} framing) within {timeout} s")


def state_of(s):
    return [int(s.id), s.label]


def transition_events(reader):
    return [state_of(e.start_state) + state_of(e.goal_state) for e in reader.take(N=100)]


def scenario_lifecycle(args):
    """Walk a managed node (`-p managed:=true`) through its lifecycle as `ros2 lifecycle` and
    nav2's lifecycle manager do, every service call framed by `--framing`: the lifecycle
    services' answers, each `~/transition_event`, commands and a goal while inactive, a run
    while active, a run canceled by `deactivate`, cleanup and shutdown. With `--bad-vehicle`
    the node was started with a vehicle file that does not load: the first configure fails,
    `vehicle` is set to "" (the built-in cap), and configure is asked again."""
    dp = DomainParticipant(args.domain)
    node = args.node
    fr = args.framing
    lc = lambda svc, srv: Client(dp, node, svc, "lifecycle_msgs", srv, fr)  # noqa: E731
    change = lc("change_state", "ChangeState")
    get_state = lc("get_state", "GetState")
    states = lc("get_available_states", "GetAvailableStates")
    transitions = lc("get_available_transitions", "GetAvailableTransitions")
    graph = lc("get_transition_graph", "GetAvailableTransitions")
    set_params = Client(dp, node, "set_parameters", "rcl_interfaces", "SetParameters", fr)
    TransitionEvent = TYPES.get("lifecycle_msgs", "TransitionEvent")
    Transition = TYPES.get("lifecycle_msgs", "Transition")
    ev = DataReader(dp, Topic(dp, f"rt{node}/transition_event", TransitionEvent), qos=qos(depth=100))
    bw, cw, sr = endpoints(dp, args.ns)
    wait_matched(bw, "booster_state")
    wait_matched(cw, "separation_command")
    end = time.monotonic() + 5.0
    while time.monotonic() < end and ev.get_subscription_matched_status().current_count == 0:
        time.sleep(0.01)
    time.sleep(0.2)
    for _ in range(5):
        bw.write(booster_0464(time.time_ns()))
        time.sleep(0.02)

    def descriptions(r):
        return [[int(t.transition.id), t.transition.label] + state_of(t.start_state) + state_of(t.goal_state)
                for t in r.available_transitions]

    out = {"framing": fr, "steps": []}

    def step(label, tid=0):
        r = change(transition=Transition(id=tid, label=label))
        time.sleep(0.3)
        out["steps"].append({
            "request": [tid, label],
            "success": bool(r.success),
            "events": transition_events(ev),
            "state": state_of(get_state().current_state),
            "available": descriptions(transitions()),
        })

    ParameterValue = TYPES.get("rcl_interfaces", "ParameterValue")
    Parameter = TYPES.get("rcl_interfaces", "Parameter")

    def set_param(name, **value):
        v = dict(type=0, bool_value=False, integer_value=0, double_value=0.0, string_value="",
                 byte_array_value=[], bool_array_value=[], integer_array_value=[],
                 double_array_value=[], string_array_value=[])
        v.update(value)
        r = set_params(parameters=[Parameter(name=name, value=ParameterValue(**v))])
        return [bool(x.successful) for x in r.results]

    out["initial_state"] = state_of(get_state().current_state)
    out["available_states"] = [state_of(x) for x in states().available_states]
    out["graph"] = descriptions(graph())
    out["initial_transitions"] = descriptions(transitions())
    statuses = []

    def command_status(cid, free_flight, final=True, timeout=30.0):
        cw.write(command(time.time_ns(), cid, free_flight))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for s in sr.take(N=100):
                statuses.append(s)
            for s in statuses:
                if int(s.command_id) == cid and (int(s.phase) in (2, 3, 4, 5) or not final):
                    return status_dict(s)
            time.sleep(0.005)
        raise SystemExit(f"FAIL: no status for command {cid}")

    if args.bad_vehicle:
        DiagnosticArray = TYPES.get("diagnostic_msgs", "DiagnosticArray")
        diag = DataReader(dp, Topic(dp, "rt/diagnostics", DiagnosticArray), qos=qos(depth=10))
        step("configure")
        end = time.monotonic() + 5.0
        out["diagnostics"] = None
        while out["diagnostics"] is None and time.monotonic() < end:
            for m in diag.take(N=10):
                for st in m.status:
                    if st.name.endswith(": lifecycle"):
                        level = st.level
                        if isinstance(level, (bytes, bytearray)):
                            level = int.from_bytes(bytes(level), "little")
                        out["diagnostics"] = {"level": int(level), "message": st.message}
            time.sleep(0.05)
        out["set_vehicle"] = set_param("vehicle", type=4, string_value="")
    # Unconfigured: a command is refused.
    out["unconfigured_command"] = command_status(args.id, True)
    step("configure")
    out["inactive_command"] = command_status(args.id + 1, True)
    # A ~/separate goal while inactive (the action's services take the bare request).
    import uuid as uuidlib
    A, UUID = action_types()
    base = f"{node}/separate/_action"
    gw = DataWriter(dp, Topic(dp, f"rq{base}/send_goalRequest", A["SendGoal_Request"]), qos=qos(depth=100))
    gr = DataReader(dp, Topic(dp, f"rr{base}/send_goalReply", A["SendGoal_Response"]), qos=qos(depth=100))
    wait_matched(gw, f"{base}/send_goal")
    # The reply is volatile: the node's reply writer must have matched this reader before the
    # request goes out, or the answer is lost (discovery takes seconds on a loaded machine).
    end = time.monotonic() + 20.0
    while time.monotonic() < end and gr.get_subscription_matched_status().current_count == 0:
        time.sleep(0.01)
    if gr.get_subscription_matched_status().current_count == 0:
        print(f"{base}/send_goal: no reply writer matched within 20 s", file=sys.stderr)
    # Discovery runs each way on its own: the node's writer may learn of this reader a moment
    # after this reader learned of it. The node's reply waits for that (ros/service.rs), so the
    # request goes out at once.
    gid = args.id + 10
    g = A["Goal"](header=header(time.time_ns()), id=gid, delta_v=23.1648, free_flight=True, duration=0.0)
    gw.write(A["SendGoal_Request"](goal_id=UUID(uuid=list(uuidlib.uuid4().bytes)), goal=g))
    end = time.monotonic() + 20.0
    answer = None
    while answer is None and time.monotonic() < end:
        for r in gr.take(N=1):
            answer = bool(r.accepted)
        time.sleep(0.005)
    out["inactive_goal_accepted"] = answer
    out["inactive_goal_status"] = None
    end = time.monotonic() + 5.0
    while out["inactive_goal_status"] is None and time.monotonic() < end:
        statuses.extend(sr.take(N=100))
        for st in statuses:
            if int(st.command_id) == gid:
                out["inactive_goal_status"] = status_dict(st)
        time.sleep(0.01)
    step("activate")
    out["set_time_scale_0"] = set_param("time_scale", type=3, double_value=0.0)
    out["active_run"] = command_status(args.id + 2, True)
    # A slow run, deactivated while it runs.
    out["set_time_scale_slow"] = set_param("time_scale", type=3, double_value=0.02)
    first = command_status(args.id + 3, False, final=False)
    out["slow_run_started"] = first["phase"]
    time.sleep(0.5)
    step("deactivate")
    time.sleep(0.2)
    statuses.extend(sr.take(N=1000))
    final = [s for s in statuses if int(s.command_id) == args.id + 3 and int(s.phase) not in (0, 1)]
    out["deactivated_run"] = status_dict(final[-1]) if final else None
    step("cleanup")
    step("shutdown")
    out["after_shutdown"] = descriptions(transitions())
    out["refused"] = bool(change(transition=Transition(id=1, label="")).success)
    out["unexpected_events"] = transition_events(ev)
    print(json.dumps(out))


def scenario_services(args):
    """Every parameter service and `~/get_type_description`, each request framed by
    `--framing` (see Client), with what each answered."""
    dp = DomainParticipant(args.domain)
    node = args.node
    fr = args.framing
    rcl = lambda svc, srv: Client(dp, node, svc, "rcl_interfaces", srv, fr)  # noqa: E731
    ParameterValue = TYPES.get("rcl_interfaces", "ParameterValue")
    Parameter = TYPES.get("rcl_interfaces", "Parameter")

    def value(**v):
        full = dict(type=0, bool_value=False, integer_value=0, double_value=0.0, string_value="",
                    byte_array_value=[], bool_array_value=[], integer_array_value=[],
                    double_array_value=[], string_array_value=[])
        full.update(v)
        return ParameterValue(**full)

    def shown(v):
        return {"type": int(v.type), "bool": bool(v.bool_value), "integer": int(v.integer_value),
                "double": v.double_value, "string": v.string_value}

    out = {"framing": fr}
    out["list"] = sorted(rcl("list_parameters", "ListParameters")(prefixes=[], depth=0).result.names)
    d = rcl("describe_parameters", "DescribeParameters")(names=["time_scale", "publish_every", "nope"])
    out["describe"] = [
        {"name": x.name, "type": int(x.type), "read_only": bool(x.read_only),
         "floating_point_range": [[r.from_value, r.to_value] for r in x.floating_point_range],
         "integer_range": [[int(r.from_value), int(r.to_value)] for r in x.integer_range]}
        for x in d.descriptors
    ]
    get = rcl("get_parameters", "GetParameters")
    out["get"] = [shown(v) for v in get(names=["time_scale", "integrator", "nope"]).values]
    out["types"] = [int(t) for t in rcl("get_parameter_types", "GetParameterTypes")(
        names=["time_scale", "integrator", "nope"]).types]
    setp = rcl("set_parameters", "SetParameters")
    r = setp(parameters=[Parameter(name="time_scale", value=value(type=3, double_value=2.5)),
                         Parameter(name="time_scale", value=value(type=3, double_value=-1.0))])
    out["set"] = [[bool(x.successful), x.reason] for x in r.results]
    atomic = rcl("set_parameters_atomically", "SetParametersAtomically")
    r = atomic(parameters=[Parameter(name="publish_every", value=value(type=2, integer_value=5)),
                           Parameter(name="integrator", value=value(type=4, string_value="euler"))])
    out["atomic_refused"] = [bool(r.result.successful), r.result.reason]
    out["after_atomic"] = [shown(v) for v in get(names=["time_scale", "publish_every", "integrator"]).values]
    with open(os.path.join(ROOT, "tests", "data", "jazzy_type_hashes.json"), encoding="utf-8") as f:
        golden = json.load(f)
    td = Client(dp, node, "get_type_description", "type_description_interfaces", "GetTypeDescription", fr)
    r = td(type_name="nosecap_msgs/msg/CapState", type_hash=golden["nosecap_msgs/msg/CapState"],
           include_type_sources=False)
    out["type_description"] = {"successful": bool(r.successful),
                               "hash": rihs01(r.type_description) if r.successful else None,
                               "golden": golden["nosecap_msgs/msg/CapState"]}
    print(json.dumps(out))


def action_types(header=False):
    """The IDL structs of nosecap_msgs/action/Separate as rosidl expands it (Goal, Result,
    Feedback; SendGoal and GetResult requests and responses; FeedbackMessage); with `header`,
    the service requests and responses as rmw_cyclonedds_cpp serializes them (its request header
    `cdds_request_header_t`, uint64 guid and int64 seq, ahead of the fields)."""
    with open(os.path.join(ROOT, "msg", "action", "Separate.action"), encoding="utf-8") as f:
        goal, result, feedback = re.split(r"^---\s*$", f.read(), flags=re.M)
    ns = "nosecap_msgs::action::dds_::Separate_"
    part = {
        name: TYPES.struct("nosecap_msgs", f"Separate_{name}", f"{ns}{name}_", text)
        for name, text in (("Goal", goal), ("Result", result), ("Feedback", feedback))
    }
    UUID = TYPES.get("unique_identifier_msgs", "UUID")
    Time = TYPES.get("builtin_interfaces", "Time")
    t = {
        "SendGoal_Request": {"goal_id": UUID, "goal": part["Goal"]},
        "SendGoal_Response": {"accepted": types.uint8, "stamp": Time},
        "GetResult_Request": {"goal_id": UUID},
        "GetResult_Response": {"status": types.int8, "result": part["Result"]},
        "FeedbackMessage": {"goal_id": UUID, "feedback": part["Feedback"]},
    }
    out = dict(part)
    for name, fields in t.items():
        framed = header and name != "FeedbackMessage"
        if framed:
            fields = {"header_guid": types.uint64, "header_seq": types.int64, **fields}
        out[name] = make_idl_struct(f"Separate_{name}" + ("_h_" if framed else "_"), f"{ns}{name}_", fields)
    return out, UUID


class ActionService:
    """One of an action client's three service endpoints, framed as `framing`'s rmw frames its
    requests (see `Client`): `send` writes a request and returns its sequence number; `reply`
    takes the next reply meant for this client, and for the cyclone framing checks that it
    echoes the request header of request `seq`."""

    def __init__(self, dp, base, name, req, resp, framing):
        self.framing, self.name, self.Req = framing, f"{base}/{name}", req
        self.writer = DataWriter(dp, Topic(dp, f"rq{base}/{name}Request", req), qos=qos(depth=100))
        self.reader = DataReader(dp, Topic(dp, f"rr{base}/{name}Reply", resp), qos=qos(depth=100))
        self.guid = int(self.writer.instance_handle) & 0xFFFFFFFFFFFFFFFF
        self.seq = 0
        self.headers_echoed = 0
        wait_matched(self.writer, self.name)
        end = time.monotonic() + 5.0
        while time.monotonic() < end and self.reader.get_subscription_matched_status().current_count == 0:
            time.sleep(0.01)

    def send(self, **fields):
        self.seq += 1
        if self.framing == "cyclone":
            fields = dict(header_guid=self.guid, header_seq=self.seq, **fields)
        self.writer.write(self.Req(**fields))
        return self.seq

    def reply(self, seq, timeout=20.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for r in self.reader.take(N=1):
                if self.framing == "cyclone":
                    if int(r.header_guid) != self.guid:
                        continue  # another client's reply
                    if int(r.header_seq) != seq:
                        raise SystemExit(f"FAIL: {self.name}: reply to seq {r.header_seq}, waited for {seq}")
                    self.headers_echoed += 1
                return r
            time.sleep(0.005)
        raise SystemExit(f"FAIL: no reply from {self.name} ({self.framing} framing) to request {seq} within {timeout} s")


def scenario_action(args):
    """Drive ~/separate as a ROS 2 action client does (see the module docstring), its service
    requests framed as `--framing`'s rmw frames them."""
    import uuid as uuidlib

    dp = DomainParticipant(args.domain)
    node = args.node
    base = f"{node}/separate/_action"
    framed = args.framing == "cyclone"
    A, UUID = action_types(header=framed)
    CancelReq, CancelResp = TYPES.srv("action_msgs", "CancelGoal", header=framed)
    GoalInfo = TYPES.get("action_msgs", "GoalInfo")

    send = ActionService(dp, base, "send_goal", A["SendGoal_Request"], A["SendGoal_Response"], args.framing)
    res = ActionService(dp, base, "get_result", A["GetResult_Request"], A["GetResult_Response"], args.framing)
    can = ActionService(dp, base, "cancel_goal", CancelReq, CancelResp, args.framing)
    fb_r = DataReader(dp, Topic(dp, f"rt{base}/feedback", A["FeedbackMessage"]), qos=qos(depth=1000))
    bw, _, sr = endpoints(dp, args.ns)
    wait_matched(bw, "booster_state")
    for _ in range(5):
        bw.write(booster_0464(time.time_ns()))
        time.sleep(0.02)

    def new_uuid():
        return UUID(uuid=list(uuidlib.uuid4().bytes))

    def key(u):
        return bytes(u.uuid)

    def goal(cid, free_flight):
        g = A["Goal"](header=header(time.time_ns()), id=cid, delta_v=23.1648,
                      free_flight=free_flight, duration=0.0)
        u = new_uuid()
        return u, send.reply(send.send(goal_id=u, goal=g))

    def cancel(u):
        return can.reply(can.send(goal_info=GoalInfo(goal_id=u, stamp=stamp(0))))

    feedback = {}

    def drain_feedback():
        for m in fb_r.take(N=1000):
            feedback.setdefault(key(m.goal_id), []).append(m.feedback)

    statuses = []

    def drain_status():
        statuses.extend(sr.take(N=1000))

    out = {"framing": args.framing}
    cid = args.id
    # Goal 1 accepted; its result requested at once, as rclpy's ActionClient does.
    u1, r1 = goal(cid, True)
    out["accepted_1"] = bool(r1.accepted)
    res1_seq = res.send(goal_id=u1)
    # Goal 2 while 1 runs: rejected, with the REJECTED status of the topics path.
    u2, r2 = goal(cid + 1, True)
    out["accepted_2"] = bool(r2.accepted)
    res1 = res.reply(res1_seq, timeout=60.0)
    drain_feedback()
    drain_status()
    out["result_1"] = {
        "status": int(res1.status), "outcome": int(res1.result.outcome),
        "distin": res1.result.distin, "min_clearance": res1.result.min_clearance,
        "min_clearance_bits": bits(res1.result.min_clearance), "contact": bool(res1.result.contact),
    }
    fb1 = feedback.get(key(u1), [])
    out["feedback_1"] = len(fb1)
    out["feedback_1_elapsed_increasing"] = all(a.elapsed < b.elapsed for a, b in zip(fb1, fb1[1:]))
    out["feedback_1_last"] = {"elapsed": fb1[-1].elapsed, "min_clearance_bits": bits(fb1[-1].min_clearance)} if fb1 else None
    rejected = [s for s in statuses if int(s.command_id) == cid + 1 and int(s.phase) == 4]
    out["rejected_status_2"] = rejected[0].detail if rejected else None
    final1 = [s for s in statuses if int(s.command_id) == cid and int(s.phase) in (2, 3)]
    out["final_status_1"] = status_dict(final1[-1]) if final1 else None
    # The ended goal's result again (kept), a cancel of it (terminated), and of a goal the
    # server never saw; the rejected goal's result (unknown to the server).
    again = res.reply(res.send(goal_id=u1))
    out["result_1_again"] = {"status": int(again.status), "min_clearance_bits": bits(again.result.min_clearance)}
    out["cancel_ended_return_code"] = int(cancel(u1).return_code)
    unknown = cancel(new_uuid())
    out["cancel_unknown"] = {"return_code": int(unknown.return_code), "goals": len(unknown.goals_canceling)}
    out["result_2_status"] = int(res.reply(res.send(goal_id=u2)).status)

    # Goal 3: canceled after its first feedback.
    u3, r3 = goal(cid + 2, False)
    out["accepted_3"] = bool(r3.accepted)
    res3_seq = res.send(goal_id=u3)
    end = time.monotonic() + 20.0
    while time.monotonic() < end and not feedback.get(key(u3)):
        drain_feedback()
        time.sleep(0.002)
    out["feedback_3_before_cancel"] = len(feedback.get(key(u3), []))
    cr = cancel(u3)
    out["cancel_return_code"] = int(cr.return_code)
    out["cancel_goals"] = [key(g.goal_id) == key(u3) for g in cr.goals_canceling]
    res3 = res.reply(res3_seq, timeout=30.0)
    out["result_3"] = {"status": int(res3.status), "outcome": int(res3.result.outcome),
                       "min_clearance": res3.result.min_clearance}
    time.sleep(0.3)
    drain_status()
    final3 = [s for s in statuses if int(s.command_id) == cid + 2 and int(s.phase) not in (0, 1)]
    out["final_status_3"] = status_dict(final3[-1]) if final3 else None
    out["headers_echoed"] = send.headers_echoed + res.headers_echoed + can.headers_echoed
    out["requests"] = send.seq + res.seq + can.seq
    print(json.dumps(out))


def scenario_introspect(args):
    """~/get_type_description for every nosecap type, ~/describe_parameters, one /diagnostics."""
    dp = DomainParticipant(args.domain)
    node = args.node
    names = sorted(
        "nosecap_msgs/msg/" + f[:-4] for f in os.listdir(os.path.join(ROOT, "msg", "msg")) if f.endswith(".msg")
    )
    with open(os.path.join(ROOT, "tests", "data", "jazzy_type_hashes.json"), encoding="utf-8") as f:
        golden = json.load(f)
    answers = call(
        dp, node, "get_type_description", "type_description_interfaces", "GetTypeDescription",
        [{"type_name": n, "type_hash": golden[n], "include_type_sources": True} for n in names],
        lambda r: r.successful,
    )
    types = {}
    for r in answers:
        name = r.type_description.type_description.type_name
        types[name] = {
            "served_hash": rihs01(r.type_description),
            "golden_hash": golden.get(name),
            "sources": [s.type_name for s in r.type_sources],
            "source_matches_msg_dir": any(
                s.type_name == name
                and s.raw_file_contents == open(
                    os.path.join(ROOT, "msg", "msg", name.split("/")[-1] + ".msg"), encoding="utf-8"
                ).read()
                for s in r.type_sources
            ),
        }
    refused = call(
        dp, node, "get_type_description", "type_description_interfaces", "GetTypeDescription",
        [{"type_name": "nosecap_msgs/msg/CapState", "type_hash": "RIHS01_" + "0" * 64, "include_type_sources": False}],
        lambda r: not r.successful,
    )[0]
    params = ["time_scale", "publish_every", "integrator", "step"]
    described = call(
        dp, node, "describe_parameters", "rcl_interfaces", "DescribeParameters",
        [{"names": params}],
        lambda r: len(r.descriptors) == len(params),
    )[0]
    descriptors = {
        d.name: {
            "type": int(d.type),
            "description": d.description,
            "additional_constraints": d.additional_constraints,
            "read_only": bool(d.read_only),
            "floating_point_range": [[x.from_value, x.to_value, x.step] for x in d.floating_point_range],
            "integer_range": [[int(x.from_value), int(x.to_value), int(x.step)] for x in d.integer_range],
        }
        for d in described.descriptors
    }
    DiagnosticArray = TYPES.get("diagnostic_msgs", "DiagnosticArray")
    reader = DataReader(dp, Topic(dp, "rt/diagnostics", DiagnosticArray), qos=qos(depth=1))
    end = time.monotonic() + 5.0
    diag = None
    while diag is None and time.monotonic() < end:
        for m in reader.take(N=1):
            diag = [{"name": s.name, "level": int.from_bytes(bytes(s.level), "little") if isinstance(s.level, (bytes, bytearray)) else int(s.level), "message": s.message} for s in m.status]
        time.sleep(0.05)
    print(json.dumps({"types": types, "refused": refused.failure_reason, "parameters": descriptors, "diagnostics": diag}))


def nosecap_bin():
    return os.environ.get("NOSECAP_BIN") or "nosecap"


def only_loopback():
    with open("/proc/net/dev", encoding="utf-8") as f:
        names = [line.split(":")[0].strip() for line in f.readlines()[2:]]
    return names == ["lo"]


def simulate(case):
    out = subprocess.run(
        [nosecap_bin(), "simulate", "--case", os.path.join(ROOT, "config", "cases", case), "--format", "json"],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


def with_node(domain, ros_args, scenario_args):
    """Start the node, run this script's scenario against it, stop the node (SIGTERM)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    node = subprocess.Popen(
        [nosecap_bin(), "node", "--ros-args", *ros_args],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        out = subprocess.run(
            [sys.executable, os.path.abspath(__file__), *scenario_args, "--domain", str(domain)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        if out.returncode != 0:
            raise SystemExit(f"FAIL: scenario {scenario_args}: {out.stdout}{out.stderr}")
        return json.loads(out.stdout.strip().splitlines()[-1])
    finally:
        node.terminate()
        try:
            code = node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()
            raise SystemExit("FAIL: the node did not stop within 10 s of SIGTERM")
        if code != 0:
            raise SystemExit(f"FAIL: the node exited {code} on SIGTERM: {node.stderr.read()}")


def selftest():
    if not only_loopback() and os.environ.get("CI") != "true":
        print("SKIPPED: run inside a private network namespace (unshare -n) or with CI=true")
        return 0
    failures = []

    def check(name, ok, detail):
        print(("ok   " if ok else "FAIL ") + name + ("" if ok else f": {detail}"))
        if not ok:
            failures.append(name)

    cases = [("run0464_sled.toml", True, 2, 11), ("run0464_proximity.toml", False, 3, 12)]
    for case, free_flight, phase, cid in cases:
        want = simulate(case)
        args = ["run", "--id", str(cid)] + (["--free-flight"] if free_flight else [])
        got = with_node(71, ["-p", "time_scale:=0.0"], args)
        check(f"{case}: phase", got["phase"] == phase, got)
        check(
            f"{case}: min clearance equals nosecap simulate",
            abs(got["min_clearance"] - want["min_clearance"]) <= 1e-12 * max(1.0, abs(want["min_clearance"])),
            (got["min_clearance"], want["min_clearance"]),
        )
        check(f"{case}: command id echoed", got["command_id"] == cid, got)
    got = with_node(72, ["-p", "use_sim_time:=true"], ["clock", "--id", "5"])
    check("clock: CLEARED", got["phase"] == 2, got)
    check("clock: final stamp is sim time t0 + 41 steps", got["stamp_ns"] == got["t0_ns"] + 41 * got["step_ns"], got)
    print(f"{len(cases) * 3 + 2 - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0


def main():
    if len(sys.argv) == 1:
        sys.stdout.flush()
        code = selftest()
        sys.stdout.flush()
        os._exit(code)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "scenario",
        choices=["run", "clock", "roundtrip", "graph", "introspect", "action", "lifecycle", "services"],
    )
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--id", type=int, default=1)
    ap.add_argument("--free-flight", action="store_true")
    ap.add_argument("--ns", default="", help="node namespace, e.g. /sim")
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=3.0, help="graph: how long to listen")
    ap.add_argument("--node", default="/nosecap", help="introspect: the node's full name")
    ap.add_argument("--framing", choices=["plain", "cyclone"], default="plain",
                    help="services, action: rmw_fastrtps_cpp's payload (plain) or rmw_cyclonedds_cpp's header")
    ap.add_argument("--bad-vehicle", action="store_true", help="lifecycle: the first configure fails")
    args = ap.parse_args()
    {
        "run": scenario_run,
        "clock": scenario_clock,
        "roundtrip": scenario_roundtrip,
        "graph": scenario_graph,
        "introspect": scenario_introspect,
        "action": scenario_action,
        "lifecycle": scenario_lifecycle,
        "services": scenario_services,
    }[args.scenario](args)
    sys.stdout.flush()
    # Leave without tearing down the participants one by one (Cyclone's atexit does it).
    os._exit(0)


if __name__ == "__main__":
    main()

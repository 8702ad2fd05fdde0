#!/bin/sh
# Benchmark of the nosecap ROS 2 node over loopback DDS (see benches/node_latency.rs).
# Builds in release, then runs inside a private network namespace (loopback only, with a
# multicast route) so that no DDS traffic can leave the machine. Needs root (unshare -n); for
# the floor, Cyclone DDS's C ddsperf (Debian: apt-get install cyclonedds-tools) and its Python
# binding (pip install cyclonedds). The same run measures the node, a plain ros2-client/RustDDS
# echo (this bench binary with --relay) and ddsperf ping/pong, interleaved or back to back.
#
# Then a Fast DDS 2.9 C++ peer built here from Debian's libfastrtps-dev and fastddsgen
# (benches/fastdds: its types generated from the .msg files with rosidl-tools): one
# listener-driven Fast DDS client times, interleaved, a listener-driven Fast DDS echo's round trip
# and the node's command -> first cap_pose, with their ratio. Without those packages the part
# says SKIPPED and is left out.
#
# Then, with ROS 2 Jazzy's wheels and a colcon workspace built by .ci/jazzy.sh (install, then
# colcon), the peer users would write instead: an rclpy relay, timed beside the node's
# command -> first cap_pose from one rclpy client (benches/rclpy_relay.py), with their ratio.
# Without that venv the rclpy part says so and is left out.
#   benches/node_latency.sh            # 200 runs
#   NODE_BENCH_RUNS=1000 benches/node_latency.sh
#   NODE_BENCH_PARTS=fastdds NODE_BENCH_RUNS=50 benches/node_latency.sh   # the Fast DDS part alone
#   NODE_BENCH_PARTS=rclpy NOSECAP_BIN=target/ci/jazzy/ws/install/nosecap/lib/nosecap/nosecap \
#     NODE_BENCH_RUNS=50 benches/node_latency.sh   # the rclpy part alone, on that binary
#   NODE_BENCH_PERF=1 benches/node_latency.sh   # also syscalls and switches per round trip (perf)
set -eu
cd "$(dirname "$0")/.."
parts=${NODE_BENCH_PARTS:-all}
case $parts in
  all | fastdds | rclpy) ;;
  *) echo "NODE_BENCH_PARTS=$parts: expected all, fastdds or rclpy" >&2; exit 2 ;;
esac
netns='ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo'
if [ "$parts" = all ] || [ -z "${NOSECAP_BIN:-}" ]; then
  cargo bench --bench node_latency --no-run
  exe=$(cargo bench --bench node_latency --no-run --message-format=json 2>/dev/null \
    | sed -n 's/.*"executable":"\([^"]*node_latency[^"]*\)".*/\1/p' | tail -n 1)
  [ -n "$exe" ] || { echo "cannot find the node_latency bench executable" >&2; exit 1; }
  # The node binary the bench ran (its CARGO_BIN_EXE_nosecap, the release build).
  NOSECAP_BIN=${NOSECAP_BIN:-$PWD/target/release/nosecap}
fi
if [ "$parts" = all ]; then
  unshare -n sh -c "$netns; exec '$exe' --bench"
fi
export NOSECAP_BIN
status=0

# ---- Fast DDS C++: its own echo, and the node, from one Fast DDS client ----
if [ "$parts" != rclpy ]; then
  echo
  log=target/bench/fastdds-build.log
  mkdir -p target/bench
  built=0
  sh benches/fastdds/build.sh >"$log.out" 2>"$log" || built=$?
  fastdds=$(tail -n 1 "$log.out")
  if [ "$built" -eq 0 ] && [ ! -x "$fastdds" ]; then
    built=1
  fi
  if [ "$built" -ne 0 ] && grep -q '^fastdds: missing:' "$log"; then
    echo "Fast DDS C++ echo and client: SKIPPED ($(sed -n 's/^fastdds: //p' "$log"))"
  elif [ "$built" -ne 0 ]; then
    echo "Fast DDS C++ echo and client: FAILED to build (benches/fastdds/build.sh):"
    sed 's/^/    /' "$log"
    status=1
  else
    runs=${NODE_BENCH_RUNS:-200}
    echo "| measure | p50 | p99 | max | samples |"
    echo "|---|---|---|---|---|"
    # Domain 79: apart from the RustDDS part's 77 and the rclpy part's 78. The echo and the node
    # are stopped by SIGTERM once the client is done; the client's status is the part's. Status
    # 3: a reader of the node's matched and received nothing on the untimed first command (the
    # client's row says which); start again with new processes, at most three times in all.
    attempt=1
    while :; do
      rc=0
      unshare -n sh -c "$netns
        export ROS_DOMAIN_ID=79 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
        '$fastdds' echo & echo_pid=\$!
        '$NOSECAP_BIN' node --ros-args -p time_scale:=0.0 >/dev/null & node_pid=\$!
        '$fastdds' client --runs '$runs'; rc=\$?
        kill -TERM \$echo_pid \$node_pid; wait; exit \$rc" || rc=$?
      if [ "$rc" -eq 3 ] && [ "$attempt" -lt 3 ]; then
        echo "| Fast DDS C++ part: started again with new processes (attempt $((attempt + 1)) of 3) | | | | |"
        attempt=$((attempt + 1))
        continue
      fi
      break
    done
    if [ "$rc" -ne 0 ]; then
      echo "| Fast DDS C++ part | FAILED (client status $rc, see above) | | | |"
      status=1
    fi
  fi
fi

# ---- rclpy: the relay users would write instead, and the node, from one rclpy client ----
if [ "$parts" != fastdds ]; then
  echo
  venv=${JAZZY_VENV:-target/ci/jazzy/venv}
  ws=${JAZZY_WS:-target/ci/jazzy/ws}
  if [ ! -x "$venv/bin/python" ] || [ ! -f "$ws/install/setup.bash" ]; then
    echo "rclpy relay: SKIPPED (no ROS 2 Jazzy venv and colcon workspace: bash .ci/jazzy.sh install; bash .ci/jazzy.sh colcon)"
  else
    echo "| measure | p50 | p99 | max | samples |"
    echo "|---|---|---|---|---|"
    unshare -n sh -c "$netns; exec bash .ci/jazzy.sh env python benches/rclpy_relay.py client" ||
      status=1
  fi
fi
exit $status

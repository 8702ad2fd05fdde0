#!/bin/sh
# Benchmark of the nosecap ROS 2 node over loopback DDS (see benches/node_latency.rs).
# Builds in release, then runs inside a private network namespace (loopback only, with a
# multicast route) so that no DDS traffic can leave the machine. Needs root (unshare -n); for
# the floor, Cyclone DDS's C ddsperf (Debian: apt-get install cyclonedds-tools) and its Python
# binding (pip install cyclonedds). The same run measures the node, a plain ros2-client/RustDDS
# echo (this bench binary with --relay) and ddsperf ping/pong, interleaved or back to back.
#   benches/node_latency.sh            # 200 runs
#   NODE_BENCH_RUNS=1000 benches/node_latency.sh
#   NODE_BENCH_PERF=1 benches/node_latency.sh   # also syscalls and switches per round trip (perf)
set -eu
cd "$(dirname "$0")/.."
cargo bench --bench node_latency --no-run
exe=$(cargo bench --bench node_latency --no-run --message-format=json 2>/dev/null \
  | sed -n 's/.*"executable":"\([^"]*node_latency[^"]*\)".*/\1/p' | tail -n 1)
[ -n "$exe" ] || { echo "cannot find the node_latency bench executable" >&2; exit 1; }
exec unshare -n sh -c "ip link set lo up; ip link set lo multicast on; \
  ip route add 224.0.0.0/4 dev lo; exec '$exe' --bench"

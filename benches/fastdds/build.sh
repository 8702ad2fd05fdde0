#!/bin/sh
# Builds benches/fastdds/nosecap_fastdds.cpp (the Fast DDS C++ echo and client of
# benches/node_latency.sh, and the peer of tests/it/node_fastdds.rs) against Debian's Fast DDS 2.9
# into OUT_DIR (default target/bench/fastdds), and prints the executable's absolute path on its
# last line.
#
# The message types come from the repository's .msg files (one source of truth): Debian's
# `rosidl translate --to idl` turns msg/msg/*.msg (nosecap_msgs) and src/msgs/defs/*/msg/*.msg
# (the standard packages) into ROS 2 IDL, and `fastddsgen -typeros2` generates C++ types that
# register under the ROS 2 DDS names (`nosecap_msgs::msg::dds_::SeparationCommand_`).
#
# Needs the Debian packages libfastrtps-dev, fastddsgen, rosidl-tools (with python3-catkin-pkg and
# python3-empy) and g++. Exits 3, with a line saying what is missing, when one is absent.
set -eu
cd "$(dirname "$0")/../.."
root=$PWD
out=${1:-target/bench/fastdds}
# OUT_DIR relative to the repository's root, or absolute.
case $out in /*) ;; *) out=$root/$out ;; esac
missing=
for tool in g++ fastddsgen rosidl; do
  command -v "$tool" >/dev/null 2>&1 || missing="$missing $tool"
done
[ -f /usr/include/fastdds/dds/domain/DomainParticipantFactory.hpp ] || missing="$missing libfastrtps-dev"
if [ -n "$missing" ]; then
  echo "fastdds: missing:$missing (apt-get install libfastrtps-dev fastddsgen rosidl-tools python3-catkin-pkg python3-empy g++)" >&2
  exit 3
fi

# package:directory of its msg/:type name. The types the client and the echo use, and those they
# contain.
types="builtin_interfaces:src/msgs/defs/builtin_interfaces:Time
std_msgs:src/msgs/defs/std_msgs:Header
geometry_msgs:src/msgs/defs/geometry_msgs:Point
geometry_msgs:src/msgs/defs/geometry_msgs:Quaternion
geometry_msgs:src/msgs/defs/geometry_msgs:Pose
geometry_msgs:src/msgs/defs/geometry_msgs:PoseStamped
nosecap_msgs:msg:SeparationCommand
nosecap_msgs:msg:BoosterState
nosecap_msgs:msg:ClearanceStatus"

exe=$out/nosecap_fastdds
src=benches/fastdds/nosecap_fastdds.cpp
stamp=$out/inputs.sha256
sums=$( (cat "$src" benches/fastdds/build.sh
  echo "$types" | while IFS=: read -r pkg dir name; do cat "$dir/msg/$name.msg"; done) | sha256sum)
if [ -x "$exe" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sums" ]; then
  echo "$exe"
  exit 0
fi

rm -rf "$out"
mkdir -p "$out/idl" "$out/gen" "$out/scratch"
echo "$types" | while IFS=: read -r pkg dir name; do
  (cd "$dir" && rosidl translate --to idl -o "$out/idl/$pkg" "$pkg" "msg/$name.msg") >/dev/null
  # fastddsgen also writes the types an IDL includes beside it: keep only the file's own.
  mkdir -p "$out/scratch/$name"
  # -cs: `Pose pose` is two names (its default matching ignores case).
  fastddsgen -cs -typeros2 -replace -I "$out/idl" -d "$out/scratch/$name" \
    "$out/idl/$pkg/msg/$name.idl" >"$out/scratch/$name.log" 2>&1 ||
    { cat "$out/scratch/$name.log" >&2; exit 1; }
  mkdir -p "$out/gen/$pkg/msg"
  for f in "$name.h" "$name.cxx" "${name}PubSubTypes.h" "${name}PubSubTypes.cxx"; do
    cp "$out/scratch/$name/$f" "$out/gen/$pkg/msg/$f"
  done
done
# fastddsgen includes a type of the same package as "Name.h": the generated file's own directory.
# The generated code's own warnings are none of this bench's business (-w for it).
objs=
for f in "$out"/gen/*/msg/*.cxx; do
  o=${f%.cxx}.o
  g++ -std=c++17 -O2 -w -I "$out/gen" -c "$f" -o "$o"
  objs="$objs $o"
done
# shellcheck disable=SC2086 # the object list is split on purpose
g++ -std=c++17 -O2 -Wall -Wextra -I "$out/gen" "$src" $objs -o "$exe" -lfastrtps -lfastcdr -lpthread
echo "$sums" >"$stamp"
echo "$exe"

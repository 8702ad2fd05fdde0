#!/usr/bin/env bash
# What `colcon build` installs for this package, made by the installer colcon-ros-cargo runs
# (cargo-ament-build, from crates.io, built into target/ci/tools once), then checked as ROS 2's
# tools would use it:
# - the ament index marks the package, lib/nosecap/nosecap runs (`node --help`);
# - `ros2 launch nosecap nosecap.launch.py` finds exactly one file of that name under
#   share/nosecap (ros2launch's get_share_file_path_from_package walks the share directory and
#   refuses several matches), with the params file, the RViz and Foxglove files beside it;
# - the launch file, parsed (not run: launch_ros is not installed here), declares the arguments
#   namespace, time_scale, use_sim_time and rviz, starts executable nosecap of package nosecap
#   and, under IfCondition(rviz), rviz2 with `-d` and the installed nosecap.rviz.
# Usage: .ci/check_install.sh [cargo build args, e.g. --release]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools="$root/target/ci/tools"
if [ ! -x "$tools/bin/cargo-ament-build" ]; then
    cargo install --locked --quiet cargo-ament-build --version 0.1.11 --root "$tools"
fi
export PATH="$tools/bin:$PATH"
inst="$(mktemp -d)"
trap 'rm -rf "$inst"' EXIT
cargo ament-build --install-base "$inst" -- --bins "$@"
python3 - "$inst" <<'PY'
import ast
import os
import subprocess
import sys

inst = sys.argv[1]
share = os.path.join(inst, 'share', 'nosecap')
fails = []


def check(ok, what):
    print(('ok   ' if ok else 'FAIL ') + what)
    if not ok:
        fails.append(what)


check(os.path.isfile(os.path.join(inst, 'share/ament_index/resource_index/packages/nosecap')),
      'ament index marker share/ament_index/resource_index/packages/nosecap')
check(os.path.isfile(os.path.join(share, 'package.xml')), 'share/nosecap/package.xml')
exe = os.path.join(inst, 'lib', 'nosecap', 'nosecap')
check(os.access(exe, os.X_OK), 'lib/nosecap/nosecap is executable')
if os.access(exe, os.X_OK):
    r = subprocess.run([exe, 'node', '--help'], capture_output=True, text=True)
    check(r.returncode == 0 and '--record' in r.stdout, 'lib/nosecap/nosecap node --help')

found = [os.path.join(d, f) for d, _, fs in os.walk(share) for f in fs if f == 'nosecap.launch.py']
check(len(found) == 1, f'exactly one nosecap.launch.py under share/nosecap: {found}')
if found:
    here = os.path.dirname(found[0])
    for f in ['nosecap.params.yaml', 'nosecap.rviz', 'nosecap.foxglove.json']:
        check(os.path.isfile(os.path.join(here, f)), f'{f} beside the launch file')
    tree = ast.parse(open(found[0]).read())
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]

    def name(c):
        return c.func.id if isinstance(c.func, ast.Name) else getattr(c.func, 'attr', '')

    def const(n):
        return n.value if isinstance(n, ast.Constant) else None

    declared = {const(c.args[0]) for c in calls if name(c) == 'DeclareLaunchArgument' and c.args}
    for a in ['namespace', 'time_scale', 'use_sim_time', 'rviz']:
        check(a in declared, f'launch argument {a} declared')
    nodes = [{k.arg: k.value for k in c.keywords} for c in calls if name(c) == 'Node']

    def node(pkg):
        return next((n for n in nodes if const(n.get('package')) == pkg), None)

    ours = node('nosecap')
    check(ours is not None and const(ours.get('executable')) == 'nosecap',
          'Node(package="nosecap", executable="nosecap")')
    rviz = node('rviz2')
    check(rviz is not None and const(rviz.get('executable')) == 'rviz2', 'Node(package="rviz2")')
    if rviz is not None:
        cond = rviz.get('condition')
        ok = (isinstance(cond, ast.Call) and name(cond) == 'IfCondition'
              and isinstance(cond.args[0], ast.Call) and const(cond.args[0].args[0]) == 'rviz')
        check(ok, 'rviz2 only under IfCondition(LaunchConfiguration("rviz"))')
        args = rviz.get('arguments')
        check(isinstance(args, ast.List) and const(args.elts[0]) == '-d'
              and isinstance(args.elts[1], ast.Name) and args.elts[1].id == 'rviz_config',
              'rviz2 -d rviz_config')
    src = open(found[0]).read()
    check('os.path.join(here, "nosecap.rviz")' in src, 'rviz_config is the nosecap.rviz beside it')
sys.exit(1 if fails else 0)
PY

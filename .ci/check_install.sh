#!/usr/bin/env bash
# What `colcon build` installs for this package, made by the installer colcon-ros-cargo runs
# (cargo-ament-build, from crates.io, built into target/ci/tools once), then checked as ROS 2's
# tools would use it:
# - the ament index marks the package, lib/nosecap/nosecap runs (`node --help`);
# - `ros2 launch nosecap nosecap.launch.py` finds exactly one file of that name under
#   share/nosecap (ros2launch's get_share_file_path_from_package walks the share directory and
#   refuses several matches), with the params file, the RViz and Foxglove files beside it;
# - the launch file, parsed (not run: launch_ros is not installed here), declares the arguments
#   namespace, time_scale, use_sim_time, rviz, managed and autostart, starts executable nosecap
#   of package nosecap and, under IfCondition(rviz), rviz2 with `-d` and the installed
#   nosecap.rviz; managed:=true starts it as a LifecycleNode with `managed: True`, and
#   autostart walks it up with ChangeState(TRANSITION_CONFIGURE) and, on its transition to
#   `inactive` (OnStateTransition), ChangeState(TRANSITION_ACTIVATE).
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
    for a in ['namespace', 'time_scale', 'use_sim_time', 'rviz', 'managed', 'autostart']:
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

    # managed:=true: a LifecycleNode (Jazzy's takes no `autostart`: the events below do it).
    lifecycle = [{k.arg: k.value for k in c.keywords} for c in calls if name(c) == 'LifecycleNode']
    lc = next((n for n in lifecycle if const(n.get('package')) == 'nosecap'), None)
    check(lc is not None and const(lc.get('executable')) == 'nosecap'
          and const(lc.get('name')) == 'nosecap',
          'LifecycleNode(package="nosecap", executable="nosecap", name="nosecap")')
    if lc is not None:
        check('autostart' not in lc, 'no autostart argument to Jazzy\'s LifecycleNode')
        params = lc.get('parameters')
        managed = [k for e in (params.elts if isinstance(params, ast.List) else [])
                   if isinstance(e, ast.Call) for k in e.keywords if k.arg == 'managed']
        check(len(managed) == 1 and const(managed[0].value) is True,
              'the LifecycleNode gets the parameter managed: True')
        args = lc.get('arguments')
        check(isinstance(args, ast.List) and [const(e) for e in args.elts] == ['node'],
              'the LifecycleNode runs `nosecap node`')

    def transition_of(c):
        t = next((k.value for k in c.keywords if k.arg == 'transition_id'), None)
        return t.attr if isinstance(t, ast.Attribute) else None

    changes = [c for c in calls if name(c) == 'ChangeState']
    check(any(transition_of(c) == 'TRANSITION_CONFIGURE' for c in changes),
          'autostart: ChangeState(TRANSITION_CONFIGURE)')
    on_inactive = [c for c in calls if name(c) == 'OnStateTransition'
                   and any(k.arg == 'goal_state' and const(k.value) == 'inactive' for k in c.keywords)]
    check(len(on_inactive) == 1 and any(
        isinstance(n, ast.Call) and name(n) == 'ChangeState'
        and transition_of(n) == 'TRANSITION_ACTIVATE' for n in ast.walk(on_inactive[0])),
          'autostart: on the transition to inactive, ChangeState(TRANSITION_ACTIVATE)')
sys.exit(1 if fails else 0)
PY

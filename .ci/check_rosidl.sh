#!/usr/bin/env bash
# Check the nosecap_msgs definitions with the ROS 2 IDL tool chain: `rosidl translate --to idl`
# converts every msg/msg/*.msg and msg/action/*.action (the first step of
# rosidl_generate_interfaces). Any parse error,
# bad name or bad type fails the check.
#
# Needs the Debian packages rosidl-tools, python3-catkin-pkg and python3-empy (installed by the
# CI set-up, not here). Usage: .ci/check_rosidl.sh [OUTPUT_DIR]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if ! command -v rosidl >/dev/null 2>&1; then
    echo "check_rosidl: the rosidl command is missing (Debian package rosidl-tools)" >&2
    exit 2
fi
# The Python that runs rosidl (its modules are Debian's, not those of another python3 on PATH).
py="$(head -n 1 "$(command -v rosidl)" | sed -e 's/^#! *//' -e 's/ .*//')"
[ -x "$py" ] || py=python3
out="${1:-$(mktemp -d)}"
mkdir -p "$out"

cd "$root/msg"
mapfile -t files < <(find msg -maxdepth 1 -name '*.msg' | sort)
if [ "${#files[@]}" -eq 0 ]; then
    echo "check_rosidl: no .msg files under msg/msg" >&2
    exit 1
fi

failed=0
for f in "${files[@]}"; do
    name="$(basename "$f" .msg)"
    # One file per call, so an error names its file; `-o` keeps the msg/ directory layout.
    if ! log="$(rosidl translate --to idl -o "$out" nosecap_msgs "$f" 2>&1)"; then
        echo "FAIL $f"
        echo "$log" | sed 's/^/    /'
        failed=$((failed + 1))
        continue
    fi
    idl="$out/msg/$name.idl"
    if [ ! -s "$idl" ]; then
        echo "FAIL $f: rosidl wrote no $idl"
        failed=$((failed + 1))
        continue
    fi
    # The IDL must parse with rosidl_parser (the next step of the generators) and declare the
    # struct with the .msg's fields, in order.
    if ! log="$("$py" - "$out" "msg/$name.idl" "$f" <<'PY' 2>&1
import sys
from pathlib import Path
from rosidl_adapter.parser import parse_message_file
from rosidl_parser.definition import IdlLocator, Message
from rosidl_parser.parser import parse_idl_file

out, idl, msg = sys.argv[1:4]
content = parse_idl_file(IdlLocator(Path(out), Path(idl))).content
structs = content.get_elements_of_type(Message)
if len(structs) != 1:
    sys.exit(f"{idl}: {len(structs)} message structures, expected 1")
members = [m.name for m in structs[0].structure.members]
fields = [f.name for f in parse_message_file('nosecap_msgs', msg).fields]
if members != fields:
    sys.exit(f"{idl}: members {members} differ from the .msg fields {fields}")
print(f"{len(members)} fields")
PY
)"; then
        echo "FAIL $f: the IDL does not check out"
        echo "$log" | sed 's/^/    /'
        failed=$((failed + 1))
        continue
    fi
    echo "ok   $f -> $idl ($log)"
    continue
    echo "ok   $f -> $idl"
done

# Actions: `rosidl translate` of action/*.action, and rosidl_parser finds the action with its
# goal, result and feedback structures holding the .action's fields, in order.
mapfile -t actions < <(find action -maxdepth 1 -name '*.action' 2>/dev/null | sort)
for f in "${actions[@]}"; do
    name="$(basename "$f" .action)"
    if ! log="$(rosidl translate --to idl -o "$out" nosecap_msgs "$f" 2>&1)"; then
        echo "FAIL $f"
        echo "$log" | sed 's/^/    /'
        failed=$((failed + 1))
        continue
    fi
    if ! log="$("$py" - "$out" "action/$name.idl" "$f" <<'PY' 2>&1
import sys
from pathlib import Path
from rosidl_adapter.parser import parse_action_file
from rosidl_parser.definition import Action, IdlLocator
from rosidl_parser.parser import parse_idl_file

out, idl, src = sys.argv[1:4]
content = parse_idl_file(IdlLocator(Path(out), Path(idl))).content
actions = content.get_elements_of_type(Action)
if len(actions) != 1:
    sys.exit(f"{idl}: {len(actions)} actions, expected 1")
a = actions[0]
spec = parse_action_file('nosecap_msgs', src)
for part, msg, want in [('goal', a.goal, spec.goal), ('result', a.result, spec.result),
                        ('feedback', a.feedback, spec.feedback)]:
    got = [m.name for m in msg.structure.members]
    fields = [f.name for f in want.fields]
    if got != fields:
        sys.exit(f"{idl}: {part} members {got} differ from the .action's {fields}")
req = [m.name for m in a.send_goal_service.request_message.structure.members]
if req != ['goal_id', 'goal']:
    sys.exit(f"{idl}: SendGoal request {req}")
print(f"goal {len(spec.goal.fields)}, result {len(spec.result.fields)}, "
      f"feedback {len(spec.feedback.fields)} fields")
PY
)"; then
        echo "FAIL $f: the IDL does not check out"
        echo "$log" | sed 's/^/    /'
        failed=$((failed + 1))
        continue
    fi
    echo "ok   $f -> $out/action/$name.idl ($log)"
done

total=$(("${#files[@]}" + "${#actions[@]}"))
echo "check_rosidl: $((total - failed)) passed, $failed failed"
[ "$failed" -eq 0 ]

#!/usr/bin/env python3
"""How tests/data/jazzy_type_hashes.json was made: the RIHS01 hash of every .msg/.srv/.action
nosecap ships (for an action also its SendGoal and GetResult services and its Goal, Result,
Feedback and FeedbackMessage messages) (src/msgs/defs/, msg/), computed by ROS 2 Jazzy's own rosidl_adapter (.msg/.srv -> .idl),
rosidl_parser and rosidl_generator_type_description (ros2/rosidl, branch jazzy), not by nosecap.

Usage: ROSIDL=DIR python3 jazzy_type_hashes.py REPO_ROOT > jazzy_type_hashes.json, where DIR holds
the rosidl_* package directories of ros2/rosidl@jazzy (needs `lark`, `empy==3.3.4`)."""
import json, os, pathlib, sys, tempfile

sys.path[:0] = [os.environ['ROSIDL'] + '/' + p for p in
                ['rosidl_parser', 'rosidl_adapter', 'rosidl_generator_type_description',
                 'rosidl_pycommon', 'rosidl_cli']]
from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_adapter.srv import convert_srv_to_idl
from rosidl_adapter.action import convert_action_to_idl
from rosidl_parser.definition import Action, IdlLocator, Message, Service
from rosidl_parser.parser import parse_idl_file
import rosidl_generator_type_description as g
root = pathlib.Path(sys.argv[1])
out = pathlib.Path(tempfile.mkdtemp())
pkgs = {p.name: p for p in (root/'src/msgs/defs').iterdir()}
pkgs['nosecap_msgs'] = root/'msg'
individual = {}
for pkg, d in pkgs.items():
    for sub, conv in (('msg', convert_msg_to_idl), ('srv', convert_srv_to_idl),
                      ('action', convert_action_to_idl)):
        for f in sorted((d/sub).glob('*.' + sub)) if (d/sub).exists() else []:
            od = out/pkg/sub
            od.mkdir(parents=True, exist_ok=True)
            idl = conv(d, pkg, f.relative_to(d), od)
            loc = IdlLocator(str(out/pkg), f'{sub}/{f.stem}.idl')
            idl_file = parse_idl_file(loc)
            for el in idl_file.content.elements:
                if isinstance(el, Message): g.add_msg(el, individual)
                elif isinstance(el, Service): g.add_srv(el, individual)
                elif isinstance(el, Action): g.add_action(el, individual)
lookup = {k: g.serialize_individual_type_description(v.namespaced_type, v.members) for k, v in individual.items()}
res = {}
for k in individual:
    if k.endswith('_Request') or k.endswith('_Response') or k.endswith('_Event'):
        continue
    if '/action/' in k and k.endswith(('_SendGoal', '_GetResult', '_Goal', '_Result',
                                       '_Feedback', '_FeedbackMessage')):
        # The parts of an action: one entry per action, its parts in a nested map.
        continue
    full = g.extract_full_type_description(k, lookup)
    res[k] = g.calculate_type_hash(full)
    if '/action/' in k:
        res[k + ' parts'] = {
            suffix: g.calculate_type_hash(g.extract_full_type_description(k + suffix, lookup))
            for suffix in ('_SendGoal', '_GetResult', '_FeedbackMessage', '_Goal', '_Result',
                           '_Feedback')}
print(json.dumps(res, indent=1, sort_keys=True))

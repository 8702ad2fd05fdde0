#!/usr/bin/env python3
"""Check nosecap's message types with the `rosbags` library (PyPI), an implementation no one in
this project wrote.

    rosbags_hashes.py [TYPES_JSON] [--msg-dir msg/msg]

TYPES_JSON is written by `NOSECAP_TYPES_JSON=FILE cargo test --test it msgs_drift`: for every type
nosecap knows, its name, DDS name, RIHS01 hash, MCAP schema text and one CDR sample (with the
values it holds). Without it, the script runs the most recently built integration-test binary
(`it`, whose `msgs_drift` module writes it) under target/ (build it with `cargo test --no-run --test it`). For each
type this checks:

- hash:    rosbags' Jazzy type store, plus the nosecap_msgs types built from the .msg files in
           --msg-dir, computes the same RIHS01 hash (`Typestore.hash_rihs01`);
- schema:  the schema text alone (root plus `MSG:` sections) builds, in an empty type store,
           types with that same hash;
- decode:  rosbags decodes the CDR sample to the expected values;
- encode:  rosbags re-encodes those values to the same bytes.

Prints one line per failure and a closing `N passed, M failed` line; exit status 1 on failure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def to_plain(obj):
    """A decoded rosbags message as JSON-like values."""
    if hasattr(obj, '__dataclass_fields__'):
        return {
            name: to_plain(getattr(obj, name))
            for name in obj.__dataclass_fields__
            # Constants are class attributes in rosbags' classes; ROS names them upper case.
            if not name.startswith('__') and not name.isupper()
        }
    if hasattr(obj, 'tolist'):  # numpy arrays and scalars
        return to_plain(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    if isinstance(obj, bytes):
        return list(obj)
    return obj


def from_plain(typestore, typename, value):
    """Build a rosbags message of `typename` from JSON-like values."""
    import numpy as np

    msgdef = typestore.get_msgdef(typename)
    cls = typestore.types[typename]
    kwargs = {}
    for name, (kind, detail) in msgdef.fields:
        kwargs[name] = from_field(typestore, kind, detail, value[name], np)
    return cls(**kwargs)


def from_field(typestore, kind, detail, value, np):
    from rosbags.interfaces import Nodetype

    if kind == Nodetype.BASE:
        return value
    if kind == Nodetype.NAME:
        return from_plain(typestore, detail, value)
    # ARRAY / SEQUENCE: detail = ((element kind, element detail), bound)
    (ekind, edetail), _ = detail
    if ekind == Nodetype.BASE and edetail[0] != 'string':
        dtype = {
            'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8,
            'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32,
            'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
            'float32': np.float32, 'float64': np.float64,
        }[edetail[0]]
        return np.array(value, dtype=dtype)
    return [from_field(typestore, ekind, edetail, v, np) for v in value]


ROOT = Path(__file__).resolve().parents[2]


def types_from_test_binary() -> list:
    """Run the newest built integration-test binary (tests/it) to write the types JSON."""
    binaries = [
        p for p in (ROOT / 'target').glob('*/deps/it-*')
        if p.is_file() and os.access(p, os.X_OK) and p.suffix == ''
    ]
    if not binaries:
        sys.exit('rosbags_hashes: no integration-test binary (it) under target/: run '
                 '`cargo test --no-run --test it`, or pass TYPES_JSON')
    binary = max(binaries, key=lambda p: p.stat().st_mtime)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'types.json'
        env = dict(os.environ, NOSECAP_TYPES_JSON=str(out))
        subprocess.run([str(binary), '--exact', 'msgs_drift::type_infos_are_written_on_request', '--quiet'],
                       env=env, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())['types']


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('types_json', type=Path, nargs='?')
    parser.add_argument('--msg-dir', type=Path, default=ROOT / 'msg' / 'msg')
    args = parser.parse_args()

    if args.types_json is None:
        types = types_from_test_binary()
    else:
        types = json.loads(args.types_json.read_text())['types']
    store = get_typestore(Stores.ROS2_JAZZY)
    own = {}
    for path in sorted(args.msg_dir.glob('*.msg')):
        own.update(get_types_from_msg(path.read_text(), f'nosecap_msgs/msg/{path.stem}'))
    store.register(own)

    passed = failed = 0

    def result(ok: bool, what: str) -> None:
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print(f'FAIL {what}')

    for t in types:
        name = t['name']
        try:
            got = store.hash_rihs01(name)
            result(got == t['hash'], f'{name}: hash {t["hash"]}, rosbags computes {got}')
        except Exception as exc:  # noqa: BLE001 - report and go on
            result(False, f'{name}: rosbags cannot hash it: {exc}')
        try:
            alone = get_typestore(Stores.EMPTY)
            alone.register(get_types_from_msg(t['schema_text'], name))
            got = alone.hash_rihs01(name)
            result(got == t['hash'], f'{name}: schema text hashes to {got}, not {t["hash"]}')
        except Exception as exc:  # noqa: BLE001
            result(False, f'{name}: rosbags cannot build types from the schema text: {exc}')
        cdr = bytes.fromhex(t['sample_cdr_hex'])
        try:
            msg = store.deserialize_cdr(cdr, name)
            plain = to_plain(msg)
            result(plain == t['sample_value'],
                   f'{name}: rosbags decodes {plain}, expected {t["sample_value"]}')
        except Exception as exc:  # noqa: BLE001
            result(False, f'{name}: rosbags cannot decode the sample: {exc}')
        try:
            again = store.serialize_cdr(from_plain(store, name, t['sample_value']), name)
            result(bytes(again) == cdr,
                   f'{name}: rosbags encodes {bytes(again).hex()}, nosecap {cdr.hex()}')
        except Exception as exc:  # noqa: BLE001
            result(False, f'{name}: rosbags cannot encode the sample: {exc}')

    print(f'{passed} passed, {failed} failed')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())

#!/usr/bin/env python3
"""Read a rosbag2 bag with the `rosbags` library (PyPI) and dump what it decodes as JSON.

Used by the Rust tests as a reader no one in this project wrote:

    rosbags_read.py BAG [--msg-dir msg] [--out FILE] [--max-per-topic N]
    rosbags_read.py            (standalone, as .ci/test runs it)

- Opens BAG (a bag directory or a bare .mcap/.db3) with `rosbags.highlevel.AnyReader`, which
  builds the types from the schemas embedded in the bag and checks each topic's
  `type_description_hash` against the REP-2016 hash it computes (a wrong hash is an error).
- With --msg-dir, also builds the nosecap_msgs types from the .msg files there
  (`get_types_from_msg`) and checks that every nosecap_msgs type's hash computed from msg/ equals
  the hash stored in the bag.
- Decodes every message of every topic; prints per topic: type, count, hash, QoS, first and
  last log time, and the decoded messages (all, or the first N with --max-per-topic) as plain
  JSON values.
Exit status 0 on success; 1 with the error text on stderr otherwise.

Standalone (no BAG): replays every committed input bag of tests/data/bags with the nosecap
binary ($NOSECAP_BIN, else target/debug/nosecap), reads each input and output bag with rosbags
(types from msg/), decodes every message, and checks the counts against metadata.yaml and each
separation's final status against tests/data/bags/expected/.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


def to_plain(obj):
    """A rosbags message (dataclass) as JSON-able dicts/lists/numbers."""
    import numpy as np

    if isinstance(obj, (bool, int, str)) or obj is None:
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)
    if isinstance(obj, np.ndarray):
        return [to_plain(x) for x in obj.tolist()]
    if isinstance(obj, (np.generic,)):
        return to_plain(obj.item())
    if isinstance(obj, (list, tuple)):
        return [to_plain(x) for x in obj]
    if hasattr(obj, '__dataclass_fields__'):
        return {k: to_plain(getattr(obj, k)) for k in obj.__dataclass_fields__ if k != '__msgtype__'}
    if hasattr(obj, '__slots__'):
        return {k: to_plain(getattr(obj, k)) for k in obj.__slots__ if k != '__msgtype__'}
    return repr(obj)


def read_bag(bag: Path, msg_dir: Path | None, max_per_topic: int = -1) -> dict:
    """What rosbags reads from `bag` (see the module docstring)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    msg_hashes = {}
    store = get_typestore(Stores.ROS2_JAZZY)
    if msg_dir:
        types = {}
        for f in sorted(Path(msg_dir).glob('*.msg')):
            types.update(get_types_from_msg(f.read_text(), f'nosecap_msgs/msg/{f.stem}'))
        store.register(types)
        msg_hashes = {name: store.hash_rihs01(name) for name in types}

    out = {'topics': {}, 'messages': {}}
    # The typestore serves bags without embedded definitions (sqlite3 bags before Jazzy).
    with AnyReader([Path(bag)], default_typestore=store) as reader:
        for c in reader.connections:
            qos = [
                {
                    'history': q.history.name.lower(),
                    'depth': q.depth,
                    'reliability': q.reliability.name.lower(),
                    'durability': q.durability.name.lower(),
                }
                for q in getattr(c.ext, 'offered_qos_profiles', [])
            ]
            out['topics'][c.topic] = {
                'type': c.msgtype,
                'hash': c.digest,
                'qos': qos,
                'count': 0,
                'first_ns': None,
                'last_ns': None,
            }
            out['messages'][c.topic] = []
            if c.msgtype in msg_hashes and c.digest and c.digest != msg_hashes[c.msgtype]:
                raise RuntimeError(
                    f'{c.topic}: hash {c.digest} in the bag, {msg_hashes[c.msgtype]} from msg/'
                )
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            t = out['topics'][conn.topic]
            t['count'] += 1
            t['first_ns'] = timestamp if t['first_ns'] is None else t['first_ns']
            t['last_ns'] = timestamp
            lst = out['messages'][conn.topic]
            if max_per_topic < 0 or len(lst) < max_per_topic:
                lst.append({'t': timestamp, 'msg': to_plain(msg)})
    return out


def standalone() -> int:
    """Replay the committed bags and check every input and output bag with rosbags."""
    import os
    import subprocess
    import tempfile

    root = Path(__file__).resolve().parents[2]
    exe = os.environ.get('NOSECAP_BIN') or str(root / 'target/debug/nosecap')
    data = root / 'tests/data/bags'
    msg_dir = root / 'msg/msg'
    names = sorted(p.stem for p in (data / 'expected').glob('*.json'))
    if not names:
        print(f'no expectations in {data}/expected', file=sys.stderr)
        return 1
    checked = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            bag = data / name
            out = Path(tmp) / f'{name}_out'
            subprocess.run([exe, 'replay', str(bag), '-o', str(out), '--quiet'], check=True,
                           capture_output=True)
            for b in (bag, out):
                got = read_bag(b, msg_dir, max_per_topic=-1 if b == out else 0)
                meta = (b / 'metadata.yaml').read_text()
                from ruamel.yaml import YAML
                info = YAML(typ='safe').load(meta)['rosbag2_bagfile_information']
                for t in info['topics_with_message_count']:
                    topic = t['topic_metadata']['name']
                    if got['topics'][topic]['count'] != t['message_count']:
                        raise RuntimeError(
                            f'{b}: {topic}: rosbags decoded {got["topics"][topic]["count"]}, '
                            f'metadata.yaml says {t["message_count"]}'
                        )
                checked += 1
            expected = json.loads((data / 'expected' / f'{name}.json').read_text())['commands']
            statuses = got['messages']['/clearance_status']
            for e in expected:
                if not e['accepted']:
                    continue
                final = [m for m in statuses if m['msg']['command_id'] == e['id']][-1]['msg']
                want = 3 if e['outcome'] == 'contact' else 2
                if final['phase'] != want or abs(final['min_clearance'] - e['min_clearance_m']) > 1e-9:
                    raise RuntimeError(f'{name}: command {e["id"]}: final status {final}, expected {e}')
    print(f'rosbags read and decoded {checked} bags ({len(names)} inputs and their replays)')
    return 0


def main() -> int:
    if len(sys.argv) == 1:
        return standalone()
    ap = argparse.ArgumentParser()
    ap.add_argument('bag')
    ap.add_argument('--msg-dir')
    ap.add_argument('--out')
    ap.add_argument('--max-per-topic', type=int, default=-1)
    args = ap.parse_args()
    out = read_bag(Path(args.bag), Path(args.msg_dir) if args.msg_dir else None, args.max_per_topic)
    text = json.dumps(out)
    if args.out:
        Path(args.out).write_text(text)
    else:
        print(text)
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except Exception as exc:  # noqa: BLE001 - report any reader failure as the test's message
        print(f'{type(exc).__name__}: {exc}', file=sys.stderr)
        sys.exit(1)

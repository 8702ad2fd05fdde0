#!/usr/bin/env python3
"""Write an input bag for `nosecap replay` with the `rosbags` library (PyPI), as a user's
Python tooling would: Jazzy typestore, nosecap_msgs types built from the .msg files.

    rosbags_write.py BAG --msg-dir msg/msg [--compression file|message]
    rosbags_write.py            (standalone, as .ci/test runs it)

The bag (metadata version 9, MCAP) holds /booster_state at 100 Hz for 1 s (run 0464: 80 deg,
200 lb/ft^2 in Pa, sea-level density and gravity as in the report) and two commands on
/separation_command: id 1 (afterbody present) at 0.2 s and id 2 (sled, free flight) at 0.6 s,
both DV 76 ft/s. Bag time starts at 1700000000 s. With --compression, rosbags compresses it as
rosbag2 would (zstd, file or message mode: `Writer.set_compression`).

Standalone (no BAG): writes the bag into a temporary directory, replays it with the nosecap
binary ($NOSECAP_BIN, else target/debug/nosecap) and checks both separations against the
committed expectations of the same conditions (tests/data/bags/expected/run0464_afterbody.json
and run0464_sled.json).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


def standalone() -> int:
    import json
    import os
    import subprocess
    import tempfile

    root = Path(__file__).resolve().parents[2]
    exe = os.environ.get('NOSECAP_BIN') or str(root / 'target/debug/nosecap')
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'from_rosbags'
        write(bag, root / 'msg/msg')
        report = Path(tmp) / 'report.json'
        subprocess.run([exe, 'replay', str(bag), '-o', str(Path(tmp) / 'out'), '--quiet',
                        '--json', str(report)], check=True, capture_output=True)
        seps = json.loads(report.read_text())['separations']
    if [s['command_id'] for s in seps] != [1, 2]:
        print(f'expected separations 1 and 2, replay gave {seps}', file=sys.stderr)
        return 1
    data = root / 'tests/data/bags/expected'
    for s, name in zip(seps, ['run0464_afterbody', 'run0464_sled']):
        e = json.loads((data / f'{name}.json').read_text())['commands'][0]
        ok = s['outcome'] == e['outcome'] and all(
            abs(s[k] - e[k]) <= 1e-9 for k in ('distin_m', 'min_clearance_m', 'final_x_m', 'final_z_m')
        )
        if not ok:
            print(f'command {s["command_id"]}: replay {s}, expected {e}', file=sys.stderr)
            return 1
    print('a bag written by rosbags replays to the expected outcomes, DISTIN and final poses')
    return 0


def main() -> int:
    if len(sys.argv) == 1:
        return standalone()
    ap = argparse.ArgumentParser()
    ap.add_argument('bag')
    ap.add_argument('--msg-dir', required=True)
    ap.add_argument('--compression', choices=['file', 'message'])
    args = ap.parse_args()
    write(Path(args.bag), Path(args.msg_dir), args.compression)
    return 0


def write(bag: Path, msg_dir: Path, compression: str | None = None) -> None:
    """Write the bag described in the module docstring."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in sorted(Path(msg_dir).glob('*.msg')):
        types.update(get_types_from_msg(f.read_text(), f'nosecap_msgs/msg/{f.stem}'))
    store.register(types)
    BoosterState = store.types['nosecap_msgs/msg/BoosterState']
    SeparationCommand = store.types['nosecap_msgs/msg/SeparationCommand']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']

    inf = QosTime(9223372036, 854775807)

    def qos(reliability):
        return Qos(
            QosHistory.KEEP_LAST, 10, reliability, QosDurability.VOLATILE, inf, inf,
            QosLiveliness.AUTOMATIC, inf, False,
        )

    t0 = 1_700_000_000 * 10**9
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    if compression:
        writer.set_compression(CompressionMode[compression.upper()], CompressionFormat.ZSTD)
    with writer as w:
        cb = w.add_connection(
            '/booster_state', 'nosecap_msgs/msg/BoosterState', typestore=store,
            offered_qos_profiles=[qos(QosReliability.BEST_EFFORT)],
        )
        cc = w.add_connection(
            '/separation_command', 'nosecap_msgs/msg/SeparationCommand', typestore=store,
            offered_qos_profiles=[qos(QosReliability.RELIABLE)],
        )
        commands = {20: (1, False), 60: (2, True)}
        for k in range(101):
            t = t0 + k * 10_000_000
            hdr = Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id='booster')
            b = BoosterState(
                header=hdr, altitude=0.0, dynamic_pressure=9576.051797,
                angle_of_attack=math.radians(80.0), flight_path_angle=0.0, pitch_rate=0.0,
                air_density=1.2255708292, gravity=9.81456,
            )
            w.write(cb, t, store.serialize_cdr(b, 'nosecap_msgs/msg/BoosterState'))
            if k in commands:
                cid, free = commands[k]
                c = SeparationCommand(header=hdr, id=cid, delta_v=23.1648, free_flight=free, duration=0.0)
                w.write(cc, t + 1000, store.serialize_cdr(c, 'nosecap_msgs/msg/SeparationCommand'))


if __name__ == '__main__':
    try:
        sys.exit(main())
    except Exception as exc:  # noqa: BLE001 - the test prints the failure
        print(f'{type(exc).__name__}: {exc}', file=sys.stderr)
        sys.exit(1)

#!/usr/bin/env python3
"""Read nosecap's bags with Foxglove's MCAP reader (PyPI `mcap` and `mcap-ros2-support`), the
library behind Foxglove's tools: a second reader no one in this project wrote.

    mcap_read.py            (standalone, as .ci/test runs it)
    mcap_read.py FILE.mcap  (print what it decodes)

Standalone: replays every committed input bag of tests/data/bags with the nosecap binary
($NOSECAP_BIN, else target/debug/nosecap) and, for each input and output MCAP file, checks the
header profile (`ros2`), the summary (statistics, one chunk index per chunk, the `rosbag2`
metadata record), decodes every message from the bag's own `ros2msg` schemas, and compares the
counts per topic with metadata.yaml. Then cuts an output file short (a killed writer) and checks
that this reader refuses it as other readers do, while `nosecap bag recover` makes it readable.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path


def read(path: Path) -> tuple[Counter, int]:
    """Decode every message of `path`; returns counts per topic and the chunk count."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != 'ros2':
            raise RuntimeError(f'{path}: profile {header.profile!r}, not ros2')
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise RuntimeError(f'{path}: no summary section')
        if len(summary.chunk_indexes) != summary.statistics.chunk_count:
            raise RuntimeError(f'{path}: {summary.statistics.chunk_count} chunks, '
                               f'{len(summary.chunk_indexes)} chunk indexes')
        names = {m.name for m in reader.iter_metadata()}
        if 'rosbag2' not in names:
            raise RuntimeError(f'{path}: no rosbag2 metadata record')
        for s in summary.schemas.values():
            if s.encoding != 'ros2msg':
                raise RuntimeError(f'{path}: schema {s.name} encoded {s.encoding!r}')
        counts: Counter = Counter()
        last = -1
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if message.log_time < last:
                raise RuntimeError(f'{path}: messages out of log-time order')
            last = message.log_time
            if decoded is None:
                raise RuntimeError(f'{path}: {channel.topic}: not decoded')
            counts[channel.topic] += 1
        if sum(counts.values()) != summary.statistics.message_count:
            raise RuntimeError(f'{path}: decoded {sum(counts.values())} of '
                               f'{summary.statistics.message_count} messages')
        return counts, len(summary.chunk_indexes)


def metadata_counts(bag: Path) -> Counter:
    from ruamel.yaml import YAML

    info = YAML(typ='safe').load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return Counter({t['topic_metadata']['name']: t['message_count']
                    for t in info['topics_with_message_count'] if t['message_count']})


def standalone() -> int:
    root = Path(__file__).resolve().parents[2]
    exe = os.environ.get('NOSECAP_BIN') or str(root / 'target/debug/nosecap')
    data = root / 'tests/data/bags'
    files = 0
    with tempfile.TemporaryDirectory() as tmp:
        for exp in sorted((data / 'expected').glob('*.json')):
            bag = data / exp.stem
            out = Path(tmp) / f'{exp.stem}_out'
            subprocess.run([exe, 'replay', str(bag), '-o', str(out), '--quiet'], check=True,
                           capture_output=True)
            for b in (bag, out):
                for f in sorted(b.glob('*.mcap')):
                    counts, _ = read(f)
                    if counts != metadata_counts(b):
                        raise RuntimeError(f'{f}: decoded {dict(counts)}, metadata.yaml says '
                                           f'{dict(metadata_counts(b))}')
                    files += 1
        # A killed writer's file (a bag of several chunks cut short): refused here, recovered
        # by nosecap.
        sc = Path(tmp) / 'long.toml'
        sc.write_text('name = "long"\nduration_s = 30.0\nbooster_rate_hz = 1000.0\n'
                      '[[booster]]\nt = 0.0\ndynamic_pressure = 9576.051797\n'
                      'angle_of_attack_deg = 80.0\n')
        long = Path(tmp) / 'long'
        subprocess.run([exe, 'bag', 'make', str(sc), '-o', str(long)], check=True, capture_output=True)
        src = next(long.glob('*.mcap'))
        cut = Path(tmp) / 'cut.mcap'
        cut.write_bytes(src.read_bytes()[: src.stat().st_size * 2 // 3])
        try:
            read(cut)
        except Exception:  # noqa: BLE001 - any refusal is the expected behaviour
            pass
        else:
            raise RuntimeError('the MCAP reader accepted a file with no footer')
        rec = Path(tmp) / 'recovered'
        subprocess.run([exe, 'bag', 'recover', str(cut), str(rec)], check=True, capture_output=True)
        counts, chunks = read(next(rec.glob('*.mcap')))
        if not counts:
            raise RuntimeError('recovered bag is empty')
    print(f"Foxglove's MCAP reader decoded every message of {files} MCAP files, refused a cut "
          f'file and read its recovery ({sum(counts.values())} messages)')
    return 0


def main() -> int:
    if len(sys.argv) == 1:
        return standalone()
    counts, chunks = read(Path(sys.argv[1]))
    for topic, n in sorted(counts.items()):
        print(f'{topic}: {n}')
    print(f'{chunks} chunks')
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except Exception as exc:  # noqa: BLE001 - report any reader failure as the check's message
        print(f'{type(exc).__name__}: {exc}', file=sys.stderr)
        sys.exit(1)

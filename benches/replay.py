#!/usr/bin/env python3
"""Replay benchmark: `nosecap replay` throughput on a long generated bag, beside the Python
`rosbags` reader's plain read speed of the same bag, and peak memory for two bag lengths.

    python3 benches/replay.py [--nosecap target/release/nosecap] [--seconds 1000] [--work DIR]

The long bag: booster_state at 1 kHz for SECONDS s (SECONDS*1000+1 messages) and one
separation command every SECONDS/100 s (100 separations), made by `nosecap bag make`. The
short bag is the same at a tenth of the length. For each: replay wall time (decode + simulate +
encode + write), input messages per second, output messages, and peak RSS (getrusage of the
child); rosbags: time to iterate every message's raw bytes (AnyReader.messages), and to also
deserialize each booster_state. Prints a Markdown table and the machine (nproc, CPU model).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def scenario(path: Path, seconds: int) -> None:
    every = seconds / 100.0
    path.write_text(
        f'name = "bench{seconds}"\n'
        f'duration_s = {seconds}.0\n'
        'booster_rate_hz = 1000.0\n'
        '[[booster]]\nt = 0.0\ndynamic_pressure = 9576.051797\nangle_of_attack_deg = 80.0\n'
        'air_density = 1.2255708292\ngravity = 9.81456\n'
        f'[[booster]]\nt = {seconds}.0\ndynamic_pressure = 6000.0\nangle_of_attack_deg = 40.0\n'
        'air_density = 1.2255708292\ngravity = 9.81456\n'
        f'[[command]]\nt = {every / 2}\nid = 1\ndelta_v = 23.1648\n'
        f'repeat = {{ count = 100, every_s = {every} }}\n'
    )


def peak_rss(cmd: list[str]) -> tuple[float, int, str]:
    """Run `cmd` under a fresh Python wrapper and return (wall s, peak RSS KiB, stdout)."""
    wrapper = (
        'import resource,subprocess,sys,time,json;'
        't=time.perf_counter();p=subprocess.run(sys.argv[1:],capture_output=True,text=True);'
        'd=time.perf_counter()-t;'
        'print(json.dumps([p.returncode,d,resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss,p.stdout,p.stderr]))'
    )
    out = subprocess.run([sys.executable, '-c', wrapper, *cmd], capture_output=True, text=True, check=True)
    rc, dt, rss, stdout, stderr = json.loads(out.stdout)
    if rc != 0:
        sys.exit(f'{cmd} failed: {stderr}')
    return dt, rss, stdout


ROSBAGS_READ = r'''
import sys, time, json
from pathlib import Path
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
t0 = time.perf_counter()
n = 0
with AnyReader([Path(sys.argv[1])], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
    for conn, ts, raw in r.messages():
        n += 1
t1 = time.perf_counter()
m = 0
with AnyReader([Path(sys.argv[1])], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
    conns = [c for c in r.connections if c.topic == '/booster_state']
    for conn, ts, raw in r.messages(connections=conns):
        r.deserialize(raw, conn.msgtype)
        m += 1
t2 = time.perf_counter()
print(json.dumps({'messages': n, 'read_s': t1 - t0, 'decoded': m, 'decode_s': t2 - t1}))
'''


def cpu_model() -> str:
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown'


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--nosecap', default=str(ROOT / 'target/release/nosecap'))
    ap.add_argument('--seconds', type=int, default=1000)
    ap.add_argument('--work')
    args = ap.parse_args()
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix='nosecap-replay-bench-'))
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    for seconds in (args.seconds // 10, args.seconds):
        sc = work / f'bench{seconds}.toml'
        scenario(sc, seconds)
        bag = work / f'bench{seconds}'
        out = work / f'bench{seconds}_out'
        for p in (bag, out):
            shutil.rmtree(p, ignore_errors=True)
        subprocess.run([args.nosecap, 'bag', 'make', str(sc), '-o', str(bag)], check=True, capture_output=True)
        size = sum(f.stat().st_size for f in bag.iterdir())
        dt, rss, stdout = peak_rss([args.nosecap, 'replay', str(bag), '-o', str(out), '--quiet'])
        last = stdout.strip().splitlines()[-1]
        n_in = int(last.split()[0])
        n_out = int(last.split('->')[1].split()[0])
        seps = sum(1 for line in stdout.splitlines() if line.startswith('separation '))
        dt_o, rss_o, _ = peak_rss([args.nosecap, 'replay', str(bag), '-o', str(out) + '_only', '--quiet', '--no-inputs'])
        rb = subprocess.run([sys.executable, '-c', ROSBAGS_READ, str(bag)], capture_output=True, text=True, check=True)
        rbj = json.loads(rb.stdout)
        rows.append({
            'seconds': seconds, 'bag_mib': size / 2**20, 'inputs': n_in, 'outputs': n_out, 'separations': seps,
            'replay_s': dt, 'replay_rate': n_in / dt, 'replay_rss_mib': rss / 1024,
            'replay_noinputs_s': dt_o, 'replay_noinputs_rate': n_in / dt_o, 'replay_noinputs_rss_mib': rss_o / 1024,
            'rosbags_read_s': rbj['read_s'], 'rosbags_rate': rbj['messages'] / rbj['read_s'],
            'rosbags_decode_rate': rbj['decoded'] / rbj['decode_s'],
        })
        shutil.rmtree(out, ignore_errors=True)
        shutil.rmtree(str(out) + '_only', ignore_errors=True)
    print(f'Machine: {os.cpu_count()} CPUs (nproc {os.sched_getaffinity(0).__len__()}), {cpu_model()}; '
          f'Python {platform.python_version()}')
    print()
    print('| bag | inputs | separations | outputs | replay (s) | replay msg/s | peak RSS (MiB) | '
          'replay, outputs only: msg/s, RSS | rosbags read msg/s | rosbags read+decode booster_state msg/s |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        print(f"| {r['seconds']} s at 1 kHz, {r['bag_mib']:.0f} MiB | {r['inputs']} | {r['separations']} | "
              f"{r['outputs']} | {r['replay_s']:.2f} | {r['replay_rate']:,.0f} | {r['replay_rss_mib']:.1f} | "
              f"{r['replay_noinputs_rate']:,.0f}, {r['replay_noinputs_rss_mib']:.1f} MiB | {r['rosbags_rate']:,.0f} | "
              f"{r['rosbags_decode_rate']:,.0f} |")
    print()
    print(json.dumps(rows))
    if not args.work:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())

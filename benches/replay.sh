#!/bin/sh
# Replay benchmark: `nosecap replay` throughput and peak memory on generated long bags, beside
# the Python `rosbags` reader on the same bags (see benches/replay.py; needs `pip install rosbags`).
#
#   sh benches/replay.sh                 (1 M booster_state + 100 separations, and a tenth of it)
#   sh benches/replay.sh --seconds 100   (a quicker run)
set -e
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin nosecap
exec python3 benches/replay.py --nosecap target/release/nosecap "$@"

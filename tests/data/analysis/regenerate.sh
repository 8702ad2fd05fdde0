#!/bin/sh
# Regenerates the goldens of tests/it/analysis_search.rs with the program itself (see README.md).
# Run from anywhere; review the diff before committing: a change means the model changed.
set -eu
cd "$(dirname "$0")/../../.."
cargo run --release --quiet -- sweep \
  --vary angle_of_attack_deg=70:90:3 --vary free_flight=0:1:2 \
  --margin 0.02 --delta-v-range 5:45 --format csv \
  > tests/data/analysis/sweep_golden.csv
echo "wrote tests/data/analysis/sweep_golden.csv"

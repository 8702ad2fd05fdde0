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
for mode in proximity sled; do
  cargo run --release --quiet -- reliability --case "config/cases/run0464_$mode.toml" \
    --reliability 0.999 --confidence 0.9 --criterion zero-failure \
    --plot "docs/figures/reliability_run0464_$mode.svg" \
    > "tests/data/analysis/reliability_run0464_$mode.json"
  echo "wrote tests/data/analysis/reliability_run0464_$mode.json"
done

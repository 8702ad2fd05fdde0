#!/bin/sh
# Regenerates the figures of the README's design answer (run 0464, the report's design-limit
# condition: 80 deg angle of attack, 200 lb/ft^2), and prints the numbers they show.
# At the default step (the report's 2^-8 s): the contact is checked continuously between step
# ends, so the answers agree with 2^-14 s within 5 mm/s (tests/it/model_contact.rs). Set
# NOSECAP to use a binary already built.
set -eu
cd "$(dirname "$0")/../.."
if [ -z "${NOSECAP:-}" ]; then
  cargo build --release --quiet
  NOSECAP=target/release/nosecap
fi
n=$NOSECAP
step=0.00390625
out=docs/figures

echo "minimum DV that clears the pack (m/s), afterbody present (free_flight = 0) and sled (1):"
$n sweep --vary free_flight=0:1:2 --step $step --delta-v-range 0:60
echo "the same with a 0.05 m clearance margin:"
$n sweep --vary free_flight=0:1:2 --step $step --delta-v-range 0:60 --margin 0.05

# Minimum DV against angle of attack, both modes (the design-limit point is at 80 deg).
$n sweep --vary angle_of_attack_deg=60:90:7 --vary free_flight=0:1:2 --step $step \
  --delta-v-range 0:60 --margin 0.05 --plot $out/min_dv_vs_alpha.svg > /dev/null

# Figure 3 at the report's DV (76 ft/s = 23.1648 m/s) and at the 0.05 m-margin answers.
$n simulate --proximity --step $step --format json --plot $out/run0464_proximity_76fps.svg > /dev/null
$n simulate --free-flight --step $step --format json --plot $out/run0464_sled_76fps.svg > /dev/null
dv_p=$($n sweep --proximity --step $step --delta-v-range 0:60 --margin 0.05 | tail -1 | cut -d, -f1)
dv_s=$($n sweep --free-flight --step $step --delta-v-range 0:60 --margin 0.05 | tail -1 | cut -d, -f1)
$n simulate --proximity --step $step --delta-v "$dv_p" --format json \
  --plot $out/run0464_proximity_min_dv.svg > /dev/null
$n simulate --free-flight --step $step --delta-v "$dv_s" --format json \
  --plot $out/run0464_sled_min_dv.svg > /dev/null

# Dispersion (built-in spec) with the afterbody present at the report's DV and at the answer.
$n dispersion --proximity --step $step --runs 10000 --seed 1 --format text \
  --plot $out/dispersion_proximity_76fps.png
$n dispersion --proximity --step $step --runs 10000 --seed 1 --format text --delta-v "$dv_p" \
  --plot $out/dispersion_proximity_min_dv.png
# With the stated uncertainties, a DV that shows no contact in 10,000 runs.
$n dispersion --proximity --step $step --runs 10000 --seed 1 --format text --delta-v 30
# What config/nosecap.rviz shows of run 0464 with the afterbody (the node's markers and /tf, as
# `nosecap replay` writes them from the committed input bag).
tmp=$(mktemp -d)
$n replay tests/data/bags/run0464_afterbody -o "$tmp/out" --quiet > /dev/null
$n bag view "$tmp/out" -o $out/rviz_view.png --every 4 \
  --title "config/nosecap.rviz view: run 0464, afterbody present, DV 76 ft/s (CONTACT)"
rm -rf "$tmp"
echo "wrote $out"

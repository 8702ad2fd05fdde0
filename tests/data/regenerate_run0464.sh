#!/usr/bin/env bash
# Regenerates tests/data/regress_run0464.json: run 0464 (NOSECAP's Table 1 deck) in both
# integrators and both aerodynamic modes, as `nosecap simulate --format json` prints them.
# The legacy rows are cross-checked step by step against an independent Fortran reconstruction
# of NOSECAP (tests/it/seed_fortran.rs); the rk4 rows against the analytic and
# convergence tests (tests/it/model_analytic.rs). Regenerate only for a deliberate model change.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --quiet --bin nosecap
out=tests/data/regress_run0464.json
{
  echo "["
  first=1
  for integrator in legacy rk4; do
    for mode in --proximity --free-flight; do
      [ $first = 1 ] || echo ","
      first=0
      ./target/debug/nosecap simulate --dcap config/dcap/run0464.dcap --integrator "$integrator" "$mode" --format json
    done
  done
  echo "]"
} > "$out"
echo "wrote $out"

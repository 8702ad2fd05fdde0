#!/usr/bin/env bash
# The crate against the seed's algorithm, side by side, single core.
#
# The seed's algorithm is tests/fortran/nosecap.f90 (NOSECAP reconstructed from the memorandum's
# listing; the same program the test suite checks the `legacy` integrator against), compiled with
# gfortran -O2 and timed by its own `time N` mode: run 0464, one 0.16 s trajectory at 2^-8 s,
# N times, without printing. The crate is timed by the criterion benchmark benches/trajectory.rs
# (the same trajectory through `Case::run`, which also builds every sample's forces and checks the
# pack outline). Both run pinned to one CPU (CPU=1 by default), one after the other.
#
# Usage: benches/fortran_baseline.sh            (N=200000 Fortran trajectories per trial, 5 trials)
#        N=50000 TRIALS=3 CPU=0 benches/fortran_baseline.sh
set -euo pipefail
cd "$(dirname "$0")/.."

N=${N:-200000}
TRIALS=${TRIALS:-5}
CPU=${CPU:-1}
DECK=config/dcap/run0464.dcap

command -v gfortran >/dev/null || { echo "gfortran is needed (apt-get install gfortran)" >&2; exit 2; }
target=$(cargo metadata --format-version 1 --no-deps |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
out="$target/fortran_baseline"
mkdir -p "$out"
gfortran -O2 -J "$out" -o "$out/nosecap_f90" tests/fortran/nosecap.f90

echo "machine: $(nproc) CPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo "gfortran: $(gfortran --version | head -1)"
echo "rustc: $(rustc --version)"
echo "pinned to CPU $CPU; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo

# Fortran: the best of TRIALS trials per mode (the least disturbed by anything else running).
declare -A fortran
for mode in proximity sled; do
  best=""
  for _ in $(seq "$TRIALS"); do
    us=$(taskset -c "$CPU" "$out/nosecap_f90" "$DECK" "$mode" time "$N" |
      awk '/^US_PER_TRAJECTORY/ {print $2}')
    best=$(python3 -c "import sys; a=[float(x) for x in sys.argv[1:] if x]; print(min(a))" "$us" $best)
  done
  fortran[$mode]=$best
done

# The crate: build first (not pinned), then run the benchmark pinned.
cargo bench --bench trajectory --no-run >/dev/null 2>&1 || cargo bench --bench trajectory --no-run
taskset -c "$CPU" cargo bench --bench trajectory -- --noplot >"$out/criterion.log" 2>&1 ||
  { cat "$out/criterion.log" >&2; exit 1; }

median_us() {
  python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["median"]["point_estimate"] / 1000.0)' \
    "$target/criterion/trajectory/$1/new/estimates.json"
}

printf '%-22s %14s %14s %10s\n' "run 0464, 41 steps" "Fortran us" "crate us" "speed-up"
for integrator in legacy rk4; do
  for mode in proximity sled; do
    rust=$(median_us "${integrator}_${mode}")
    python3 -c 'import sys; f, r = float(sys.argv[2]), float(sys.argv[3]); print("%-22s %14.3f %14.3f %9.2fx" % (sys.argv[1], f, r, f / r))' \
      "$integrator/$mode" "${fortran[$mode]}" "$rust"
  done
done
echo
echo "Fortran: gfortran -O2, best of $TRIALS trials of $N trajectories; crate: criterion median."

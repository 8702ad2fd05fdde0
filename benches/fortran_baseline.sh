#!/usr/bin/env bash
# The crate against NOSECAP's algorithm, side by side, single core.
#
# NOSECAP's algorithm is in tests/fortran/nosecap.f90 (NOSECAP reconstructed from the memorandum's
# listing; the same program the test suite checks the `legacy` integrator against), compiled with
# gfortran -O2 and timed by its own `time N` mode: run 0464, one 0.16 s trajectory at 2^-8 s,
# N times, without printing. Its timed loop does the listing's arithmetic and nothing else (no
# I/O, no allocation, each table bracket found once, invariants outside the loop). The crate is timed by the criterion benchmark benches/trajectory.rs
# (the same trajectory through `Case::run`, which also locates the crossing and the contact on
# its trajectory and checks the pack outline). Both run pinned to one CPU (CPU=1 by default), one
# after the other.
#
# On a shared or loaded machine wall-clock figures drift; INSTRUCTIONS=1 adds a second table of
# instructions per trajectory counted by valgrind's callgrind (the same count whatever else runs).
#
# Usage: benches/fortran_baseline.sh            (N=200000 Fortran trajectories per trial, 5 trials)
#        N=50000 TRIALS=3 CPU=0 INSTRUCTIONS=1 benches/fortran_baseline.sh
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
declare -A fortran fortran_instr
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

# Dispersions at the cost of a trajectory: a 20,000-run single-thread dispersion of run 0464 on
# the sled (built-in spec; benches/analysis.rs), per run, beside the plain trajectory of the same
# case in the same benchmark run and the Fortran program's sled trajectory.
cargo bench --bench analysis --no-run >/dev/null 2>&1 || cargo bench --bench analysis --no-run
taskset -c "$CPU" cargo bench --bench analysis -- --noplot \
  'analysis/(trajectory/run0464_sled|dispersion_20000/threads=1)$' >"$out/analysis.log" 2>&1 ||
  { cat "$out/analysis.log" >&2; exit 1; }
python3 - "$target/criterion/analysis" "${fortran[sled]}" <<'PY'
import glob, json, sys
root, fortran = sys.argv[1], float(sys.argv[2])
def median_us(pattern):
    (path,) = glob.glob(f"{root}/{pattern}/new/estimates.json")
    return json.load(open(path))["median"]["point_estimate"] / 1000.0
traj = median_us("trajectory_run0464_sled")
disp = median_us("dispersion_20000_threads=1") / 20000
print()
print("%-34s %10s %12s %12s" % ("run 0464 sled, one thread", "us/run", "/trajectory", "/Fortran"))
print("%-34s %10.3f %11.2fx %11.2fx" % ("trajectory (Case::run)", traj, 1.0, traj / fortran))
print("%-34s %10.3f %11.2fx %11.2fx" % ("dispersion, 20,000 runs, per run", disp, disp / traj, disp / fortran))
print("targets: dispersion per run <= 1.2x the trajectory and <= 0.5x the Fortran trajectory")
PY

[[ "${INSTRUCTIONS:-0}" == 1 ]] || exit 0
command -v valgrind >/dev/null || { echo "INSTRUCTIONS=1 needs valgrind" >&2; exit 2; }
bench_bin=$(cargo bench --bench trajectory --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "trajectory" and m.get("executable"):
        print(m["executable"])')
# Total instructions inside the toggled function, and how many times it was called.
per_call() {
  local file=$1 fn=$2
  python3 - "$file" "$fn" <<'PY'
import re, subprocess, sys
path, fn = sys.argv[1], sys.argv[2]
text = open(path).read()
total = int(re.search(r"^(?:summary|totals): (\d+)", text, re.M).group(1))
out = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--tree=calling", path],
                     capture_output=True, text=True).stdout
calls = max(int(m.group(1).replace(",", "")) for m in re.finditer(re.escape(fn) + r"[^(\n]*\(([\d,]+)x\)", out))
print(total // calls)
PY
}
echo
printf '%-22s %14s %14s %10s\n' "callgrind" "Fortran instr" "crate instr" "ratio"
for mode in proximity sled; do
  valgrind --tool=callgrind --callgrind-out-file="$out/cg.fortran.$mode" \
    --toggle-collect='__nosecap_common_MOD_trajectory' \
    "$out/nosecap_f90" "$DECK" "$mode" time 200 >/dev/null 2>&1
  fortran_instr[$mode]=$(per_call "$out/cg.fortran.$mode" __nosecap_common_MOD_trajectory)
done
# Instructions per call of `fn` in one criterion benchmark `id` of the trajectory bench, its
# callgrind file named `name`.
crate_instr() {
  local name=$1 id=$2 fn=$3
  valgrind --tool=callgrind --callgrind-out-file="$out/cg.$name" --toggle-collect="*$fn*" \
    "$bench_bin" --bench --profile-time 1 "$id" >/dev/null 2>&1
  per_call "$out/cg.$name" "$fn"
}
for integrator in legacy rk4; do
  for mode in proximity sled; do
    rust_instr=$(crate_instr "crate.$integrator.$mode" "trajectory/$integrator/$mode" Case::run)
    python3 -c 'import sys; f, r = int(sys.argv[2]), int(sys.argv[3]); print("%-22s %14d %14d %9.2fx" % (sys.argv[1], f, r, f / r))' \
      "$integrator/$mode" "${fortran_instr[$mode]}" "$rust_instr"
  done
done
echo "callgrind: instructions per trajectory (Fortran: subroutine TRAJECTORY; crate: Case::run)."

# The same for a dispersion run: instructions inside Campaign::run_range (the draws, the
# dispersed case, the run, the records) per run of the 20,000-run single-thread campaign.
analysis_bin=$(cargo bench --bench analysis --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "analysis" and m.get("executable"):
        print(m["executable"])')
valgrind --tool=callgrind --callgrind-out-file="$out/cg.dispersion" \
  --toggle-collect='*Campaign::run_range*' \
  "$analysis_bin" --bench --profile-time 1 'analysis/dispersion_20000/threads=1' >/dev/null 2>&1
valgrind --tool=callgrind --callgrind-out-file="$out/cg.trajectory_sled" \
  --toggle-collect='*Case::run*' \
  "$analysis_bin" --bench --profile-time 1 'analysis/trajectory/run0464_sled' >/dev/null 2>&1
disp_instr=$(($(per_call "$out/cg.dispersion" Campaign::run_range) / 20000))
traj_instr=$(per_call "$out/cg.trajectory_sled" Case::run)
python3 -c 'import sys; d, t, f = map(int, sys.argv[1:]); print("%-34s %10d %11.2fx %11.2fx" % ("dispersion run (sled), instr", d, d / t, d / f))' \
  "$disp_instr" "$traj_instr" "${fortran_instr[sled]}"
echo "callgrind: dispersion instructions per run against Case::run (same case) and the Fortran."

# The contact check's cost (issue figures, one commit): run 0464, rk4, afterbody as the bare
# trajectory (`Case::trajectory`: the same steps, no DIST, no contact check), with the report's
# one corner checked continuously (`srb_nose_cap_dist.toml`) and with the whole outline (the
# benchmark group `contact` of benches/trajectory.rs), against the lean Fortran's proximity
# trajectory (one point, DIST at step ends).
bare_instr=$(crate_instr contact.bare contact/rk4/proximity/bare_trajectory Case::trajectory)
echo
printf '%-34s %12s %12s %12s\n' "run 0464 rk4 afterbody, callgrind" "instr" "/bare" "/Fortran"
python3 -c 'import sys; b, f = map(int, sys.argv[1:]); print("%-34s %12d %11.2fx %11.2fx" % ("bare trajectory (no check)", b, 1.0, b / f))' \
  "$bare_instr" "${fortran_instr[proximity]}"
for name in single_corner whole_outline; do
  instr=$(crate_instr "contact.$name" "contact/rk4/proximity/$name" Case::run)
  python3 -c 'import sys; n, i, b, f = sys.argv[1], *map(int, sys.argv[2:]); print("%-34s %12d %11.2fx %11.2fx   check adds %.2fx the bare trajectory" % (n, i, i / b, i / f, (i - b) / b))' \
    "$name" "$instr" "$bare_instr" "${fortran_instr[proximity]}"
done
echo "targets: the whole-outline check adds at most 1.0x the bare trajectory; the one corner takes"
echo "at least 1.5x fewer instructions than the lean Fortran (/Fortran <= 0.67x)."

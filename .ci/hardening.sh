#!/usr/bin/env bash
# The hardening campaign (docs/hardening.md), longer than `cargo test` runs it:
#   fuzz       tests/it/fuzz_inputs.rs with NOSECAP_FUZZ_CASES cases per property (default 50000)
#   soak       tests/it/soak_node.rs for NOSECAP_SOAK_S seconds (default 90)
#   faults     tests/it/hardening_faults.rs (endpoints that come and go, restarts, recording under
#              SIGTERM, SIGKILL and a full disk)
#   physics    tests/it/hardening_physics.rs (every input field at extreme values, over DDS)
#   garbage    tests/peers/garbage_dds.py --count NOSECAP_GARBAGE_COUNT (default 2000)
#   security   tests/it/hardening_security.rs, built with `--features security` (needs OpenSSL:
#              Debian libssl-dev, pkg-config and the openssl command); HARDENING_SECURITY=0
#              skips it
#
# Builds run as invoked (cargo may fetch); every test runs inside a fresh private network
# namespace with only loopback up (multicast routed to it), so no DDS traffic leaves the
# machine. Uses the profile of .ci/test (CI_PROFILE: debug by default, so its builds are reused; CI_RELEASE=1 for
# --release) so its builds are reused. Exits non-zero if any stage fails; prints a summary.
set -euo pipefail
cd "$(dirname "$0")/.."

export CARGO_TERM_COLOR=never
case "${CI_PROFILE:-debug}" in
  release) profile=(--release) bin_dir=target/release ;;
  opt-deps) profile=(--config 'profile.dev.package."*".opt-level=2') bin_dir=target/debug ;;
  *) profile=() bin_dir=target/debug ;;
esac
[[ "${CI_RELEASE:-0}" != 1 ]] || { profile=(--release); bin_dir=target/release; }
export NOSECAP_FUZZ_CASES="${NOSECAP_FUZZ_CASES:-50000}"
export NOSECAP_SOAK_S="${NOSECAP_SOAK_S:-90}"
garbage_count="${NOSECAP_GARBAGE_COUNT:-2000}"
log_dir=target/ci/hardening
mkdir -p "$log_dir"

netns=(unshare -n bash -c 'set -e
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  exec "$@"' netns)

summary=()
failed=0
stage() {
  local name=$1 limit=$2
  shift 2
  local start rc
  echo
  echo "=== hardening $name: $*"
  start=$(date +%s)
  set +e
  timeout --kill-after=30 "$limit" "$@" 2>&1 | tee "$log_dir/$name.log"
  rc=${PIPESTATUS[0]}
  if [[ ($rc -eq 124 || $rc -eq 137) && "${RETRY_ON_HANG:-0}" == 1 ]]; then
    # No result within the limit (not a failed assertion): see docs/hardening.md, F11.
    echo "=== hardening $name: no result within $limit s; retrying once (docs/hardening.md F11)"
    timeout --kill-after=30 "$limit" "$@" 2>&1 | tee "$log_dir/$name.retry.log"
    rc=${PIPESTATUS[0]}
  fi
  set -e
  local status=ok
  [[ $rc -eq 0 ]] || { status="FAILED (exit $rc)"; failed=$((failed + 1)); }
  summary+=("$(printf '%-10s %6d s  %s' "$name" $(($(date +%s) - start)) "$status")")
  return 0
}

# The integration-test binary (tests/it), built first (outside the namespace), then run inside
# it once per stage with the stage's module as the filter (`--include-ignored`: the DDS tests
# are marked ignored outside a namespace).
# Cargo's messages and the compiler's diagnostics go to $log_dir/build.log; a failed build
# prints its last lines.
test_bin() {
  cargo test "${profile[@]}" "$@" --no-run --message-format=json-render-diagnostics 2>>"$log_dir/build.log" |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["kind"] == ["test"]:
        print(m["executable"])' | tail -n 1
}

cargo build "${profile[@]}" --bins
export NOSECAP_BIN="$PWD/$bin_dir/nosecap"
export CI=true

it=$(test_bin --test it) || it=""
stage fuzz 1800 "$it" fuzz_inputs:: --test-threads 2

stage soak $((NOSECAP_SOAK_S + 300)) "${netns[@]}" "$it" soak_node:: --include-ignored --nocapture

stage faults 900 "${netns[@]}" "$it" hardening_faults:: --include-ignored --nocapture

stage physics 900 "${netns[@]}" "$it" hardening_physics:: --include-ignored --nocapture

stage garbage 900 "${netns[@]}" python3 tests/peers/garbage_dds.py --count "$garbage_count"

if [[ "${HARDENING_SECURITY:-1}" == 1 ]]; then
  security=$(test_bin --features security --test it) || security=""
  if [[ -z "$security" ]]; then
    # Once more on one job (a compiler killed for memory fails the first), then give up.
    echo "hardening: the security build failed; free space: $(df -h . | awk 'NR == 2 {print $4}'); retrying with -j 1"
    security=$(test_bin -j 1 --features security --test it) || security=""
  fi
  if [[ -n "$security" ]]; then
    # The stage takes about 15 s; a hang inside the DDS Security handshake gets one retry.
    RETRY_ON_HANG=1 stage security 240 "${netns[@]}" "$security" hardening_security:: --include-ignored --nocapture
  else
    echo "hardening: the security build failed (cargo test --features security --test it); its last lines:"
    tail -n 40 "$log_dir/build.log"
    summary+=("$(printf '%-10s %6s    %s' security - 'FAILED (build)')")
    failed=$((failed + 1))
  fi
fi

echo
echo "=== hardening summary (logs in $log_dir)"
printf '%s\n' "${summary[@]}"
[[ $failed -eq 0 ]]

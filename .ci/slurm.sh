#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, and a sharded campaign through it compared with the
# single-process answer bit for bit.
#
# Runs inside the caller's network namespace (.ci/test gives it one with loopback only; run it
# alone as `unshare -n bash .ci/slurm.sh` after `ip link set lo up` inside): munged
# (its own key, made here), slurmctld and slurmd (slurm.conf written here for localhost,
# 127.0.0.1, state in a temporary folder) all talk over loopback and unix sockets. Then, for
# `reliability` and for `dispersion` of run 0464:
#   1. the campaign in one process;
#   2. config/slurm/submit.sh: a job array of shards (`--shard auto`) and a merge job that
#      depends on it (afterok); wait for the merge;
#   3. `cmp` of the two outputs.
# Stops every daemon it started, by pid. Without Slurm (`slurmctld` not installed) it says
# SKIPPED and exits 3, which .ci/test reports as a skip, never as a pass.
#
# Needs: NOSECAP_BIN (the nosecap binary). Debian packages slurm-wlm and munge (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "SKIPPED: slurm-wlm / munge not installed (apt-get install slurm-wlm munge)"
  exit 3
fi
bin=${NOSECAP_BIN:?NOSECAP_BIN must name the nosecap binary}
work=$(mktemp -d /tmp/nosecap-slurm.XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  if [[ $rc -ne 0 ]]; then
    for f in "$work"/*.log "$work"/*.out "$work"/out-*/*.log; do
      [[ -f $f ]] && { echo "--- $f"; tail -n 40 "$f"; }
    done
  fi
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

# Slurm resolves even numeric addresses with AI_ADDRCONFIG, which finds nothing where loopback
# is the only interface with only 127.0.0.1: a second address on the loopback device (TEST-NET-1,
# 192.0.2.1/32) satisfies it. Traffic stays on loopback; daemons and clients use 127.0.0.1.
if ! ip -4 addr show | grep -v '127.0.0.1' | grep -q inet; then
  ip addr add 192.0.2.1/32 dev lo ||
    echo "note: could not add an address to lo (not in a private network namespace?)"
fi

# munge: a key of our own, a socket of our own.
mkdir -p "$work/munge"
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" status=none
chmod 755 "$work/munge"
chmod 400 "$work/munge/munge.key"
munge_socket="$work/munge/munge.socket"
munged --force --foreground --key-file="$work/munge/munge.key" --socket="$munge_socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge.log" --seed-file="$work/munge/seed" \
  >"$work/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $munge_socket ]] && break; sleep 0.1; done

cpus=$(nproc)
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=nosecap-ci
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1024 State=UNKNOWN
PartitionName=ci Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -i -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 120); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1 || true)
  [[ $state == idle ]] && break
  sleep 0.5
done
echo "slurm: $(sinfo --version), node state: ${state:-none}"
[[ $state == idle ]] || { echo "the node did not come up"; exit 1; }

# Submit, wait for the merge job to leave the queue, and compare with one process.
campaign() {
  local name=$1 shards=$2
  shift 2
  local out="$work/out-$name"
  "$bin" "$@" -o "$work/$name.single.json"
  read -r array merge < <(NOSECAP="$bin" config/slurm/submit.sh "$shards" "$out" "$@")
  echo "$name: array job $array ($shards tasks), merge job $merge"
  for _ in $(seq 600); do
    [[ -z $(squeue -h -j "$array,$merge" 2>/dev/null) ]] && break
    sleep 0.5
  done
  [[ -f "$out/$1.json" ]] || { echo "$name: the merge wrote no $out/$1.json"; exit 1; }
  local n
  n=$(ls "$out"/shard-*.json | wc -l)
  [[ $n -eq $shards ]] || { echo "$name: $n shard outputs, not $shards"; exit 1; }
  if cmp "$work/$name.single.json" "$out/$1.json"; then
    echo "$name: Slurm ($shards shards + merge) equals the single process, bit for bit"
  else
    diff "$work/$name.single.json" "$out/$1.json" | head -20
    exit 1
  fi
}
campaign reliability 3 reliability --case config/cases/run0464_sled.toml --reliability 0.99 --runs 460 \
  --delta-v-range 2:42 --delta-v-points 5 --tolerance 0.5
campaign dispersion 4 dispersion --case config/cases/run0464_proximity.toml --runs 1000 \
  --seed 5
echo "slurm: 2 passed"

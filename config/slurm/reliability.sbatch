#!/usr/bin/env bash
# One task of a nosecap campaign on Slurm: in a job array, shard $SLURM_ARRAY_TASK_ID of the
# array (`--shard auto`); outside one (the dependent merge job), the merge of every shard.
# Submitted by submit.sh beside this file, which see.
#
# Arguments: OUTDIR COMMAND [nosecap arguments of the campaign...]
#   COMMAND is `reliability` or `dispersion`; the campaign arguments must be the same for the
#   shards and the merge (the merge refuses shards of another campaign).
# Environment: NOSECAP, the nosecap binary (default: `nosecap` on PATH).
#SBATCH --job-name=nosecap
#SBATCH --cpus-per-task=1
set -euo pipefail
out=$1 command=$2
shift 2
nosecap=${NOSECAP:-nosecap}
threads=${SLURM_CPUS_PER_TASK:-1}
if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
  exec "$nosecap" "$command" "$@" --threads "$threads" --shard auto \
    -o "$out/shard-$SLURM_ARRAY_TASK_ID.json"
else
  shopt -s nullglob
  shards=("$out"/shard-*.json)
  [[ ${#shards[@]} -gt 0 ]] || { echo "no shard outputs in $out" >&2; exit 2; }
  exec "$nosecap" "$command" "$@" --threads "$threads" --merge "${shards[@]}" \
    -o "$out/$command.json"
fi

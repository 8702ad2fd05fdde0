#!/usr/bin/env bash
# Submit a nosecap campaign to Slurm as a job array of SHARDS tasks and a merge job that runs
# once every task has succeeded (--dependency=afterok). Prints the two job ids.
#
# Usage: config/slurm/submit.sh SHARDS OUTDIR COMMAND [campaign arguments...]
#   e.g. config/slurm/submit.sh 16 runs/0464 reliability --case config/cases/run0464_proximity.toml
#   The answer is OUTDIR/COMMAND.json, the same, bit for bit, as the campaign run in one process.
# Extra sbatch options (partition, account, time): SBATCH_OPTS="--partition=batch --time=1:00:00".
# Environment: NOSECAP, the nosecap binary on the compute nodes (default: `nosecap` on PATH).
set -euo pipefail
[[ $# -ge 3 ]] || { sed -n '2,10p' "$0" >&2; exit 2; }
shards=$1 out=$2 command=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_OPTS:-} --array=1-"$shards" \
  --output="$out/shard-%a.log" "$here/reliability.sbatch" "$out" "$command" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --output="$out/merge.log" "$here/reliability.sbatch" "$out" "$command" "$@")
echo "${array} ${merge%%;*}"

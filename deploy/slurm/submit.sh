#!/usr/bin/env bash
# Runs an echopipe bench or sweep as a SLURM job array of SHARDS shards, then merges them.
#
#   deploy/slurm/submit.sh SHARDS OUT echopipe-command [options...]
#   deploy/slurm/submit.sh 8 $PWD/run bench --family mixed --layouts 200 --seeds 10
#
# OUT must be on a file system every node sees. The merged results land in OUT/merged.
# Options are passed as words: paths with spaces are not supported. Set ECHOPIPE to the
# binary if it is not on the nodes' PATH (for instance ECHOPIPE=$PWD/target/release/echopipe).
set -euo pipefail
if [ $# -lt 3 ]; then
  sed -n '2,9p' "$0" >&2
  exit 2
fi
SHARDS=$1 OUT=$2
shift 2
case $SHARDS in '' | *[!0-9]* | 0) echo "submit.sh: SHARDS must be a positive whole number, got '$SHARDS'" >&2; exit 2 ;; esac
export SHARDS OUT BENCH_ARGS="$*" ECHOPIPE=${ECHOPIPE:-echopipe}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"
array=$(sbatch --parsable --array=1-"$SHARDS" --export=ALL "$here/bench.sbatch")
merge=$(sbatch --parsable --dependency=afterok:"${array%%;*}" --export=ALL "$here/merge.sbatch")
echo "queued shards as job ${array%%;*} (array 1-$SHARDS) and the merge as job ${merge%%;*}; results in $OUT/merged"

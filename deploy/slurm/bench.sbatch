#!/usr/bin/env bash
#SBATCH --job-name=echopipe-bench
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=%x-%A_%a.out
#
# One shard of an `echopipe bench` (or `echopipe sweep`) run per array task: task K of an
# array of SHARDS tasks runs `--shard K/SHARDS` into $OUT/shard-K. Queue it with submit.sh,
# which also queues the merge; or by hand:
#   SHARDS=8 OUT=$PWD/run BENCH_ARGS="bench --family mixed --layouts 200 --seeds 10" \
#     sbatch --array=1-8 --export=ALL bench.sbatch
# Environment: SHARDS, OUT, BENCH_ARGS (the echopipe command and its options, without
# --shard and --out), ECHOPIPE (the binary; default `echopipe` on PATH).
set -euo pipefail
: "${OUT:?set OUT to the run folder}" "${BENCH_ARGS:?set BENCH_ARGS to the echopipe command and options}"
ECHOPIPE=${ECHOPIPE:-echopipe}
K=${SLURM_ARRAY_TASK_ID:?submit as an array job (sbatch --array=1-N)}
N=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set SHARDS to the array size}}
# Results do not depend on the thread count; use the cores SLURM gave the task.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# shellcheck disable=SC2086 # BENCH_ARGS is a list of words
"$ECHOPIPE" $BENCH_ARGS --shard "$K/$N" --out "$OUT/shard-$K"

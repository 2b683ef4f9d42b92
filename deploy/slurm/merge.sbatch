#!/usr/bin/env bash
#SBATCH --job-name=echopipe-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=%x-%j.out
#
# Merges the SHARDS shard folders $OUT/shard-1 … $OUT/shard-SHARDS into $OUT/merged: the same
# bench.csv (byte for byte), summary.md and plots as one unsharded run. Queued by submit.sh
# after every array task has succeeded.
set -euo pipefail
: "${OUT:?set OUT to the run folder}" "${SHARDS:?set SHARDS to the number of shards}"
ECHOPIPE=${ECHOPIPE:-echopipe}
dirs=()
for k in $(seq 1 "$SHARDS"); do
  dirs+=("$OUT/shard-$k")
done
"$ECHOPIPE" merge "${dirs[@]}" --out "$OUT/merged"

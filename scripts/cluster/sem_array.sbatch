#!/bin/bash
# A Slurm job array computing every tile of a bulk SEM plan (docs/scale.md):
#   umbra sem DSM.tif --all --max-distance 300 --svf svf --plan plan.json --tiles 64
#   sbatch --array=0-63 scripts/cluster/sem_array.sbatch plan.json tiles/
#   umbra mosaic plan.json -o cube.vrt --tiles-dir tiles/      (after the array has finished)
# Size --mem from the plan's "memory_estimate_bytes" (one tile's working memory) with a margin;
# a tile that ran before is skipped, so resubmitting the array after a failure redoes only the
# missing tiles.
#SBATCH --job-name=umbra-sem
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --output=umbra-sem-%A_%a.log
set -euo pipefail
plan=${1:?plan.json}
tiles=${2:-}
umbra=${UMBRA:-umbra}
exec "$umbra" --threads "${SLURM_CPUS_PER_TASK:-0}" sem --plan "$plan" \
  --tile "${SLURM_ARRAY_TASK_ID:?run it as a job array}" ${tiles:+-o "$tiles"}

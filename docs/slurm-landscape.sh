#!/usr/bin/env bash
# Shape-morphing error landscapes split over a Slurm job array, then merged.
#
#   mkdir -p logs    # Slurm opens the --output file before the script runs
#   sbatch --array=1-16 docs/slurm-landscape.sh      # 16 shards, one per array task
#   sbatch --dependency=afterok:<jobid> --wrap "elastica merge results/landscape"
#
# Each task solves every 16th width line (line i is width i mod (width count) of the
# (i div (width count))-th G value) and writes results/landscape.part-K-of-16;
# `elastica merge` checks that all 16 parts of one run are there (naming any missing,
# duplicated, damaged or foreign part), refines W*(K) and fits it as an unsharded run
# does, and writes results/landscape/ (landscape.csv, wstar.csv, fit.json and, unless
# the tasks ran with --no-png, the PNGs): the same bytes one unsharded run writes. Every
# task must get the same flags; a --target-csv must be the same file, at the same path,
# when the merge runs (the merge checks its hash).
#SBATCH --job-name=elastica-landscape
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=logs/landscape-%A-%a.out
set -euo pipefail
N="${SLURM_ARRAY_TASK_COUNT:?run as a job array: sbatch --array=1-N}"
K="${SLURM_ARRAY_TASK_ID:?}"
mkdir -p results logs
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
elastica morph-landscape --G 0.5,1,2,4 --K 0.5:3:400 --W 0:0.6:400 --no-png \
    --shard "$K/$N" --out results/landscape

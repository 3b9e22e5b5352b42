#!/usr/bin/env bash
# A phase diagram split over a Slurm job array, then merged.
#
#   mkdir -p logs    # Slurm opens the --output file before the script runs
#   sbatch --array=1-16 docs/slurm-phase.sh          # 16 shards, one per array task
#   sbatch --dependency=afterok:<jobid> --wrap "elastica merge results/phase.csv"
#
# Each task solves every 16th grid line (from line K-1) and writes
# results/phase.csv.part-K-of-16; `elastica merge` checks that all 16 parts of one run
# are there (naming any missing, duplicated or foreign part) and writes
# results/phase.csv and results/phase.lines.csv, the same bytes one unsharded run
# writes. Every task must get the same grid flags.
#SBATCH --job-name=elastica-phase
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=logs/phase-%A-%a.out
set -euo pipefail
N="${SLURM_ARRAY_TASK_COUNT:?run as a job array: sbatch --array=1-N}"
K="${SLURM_ARRAY_TASK_ID:?}"
mkdir -p results logs
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
elastica phase --regime mixed --G 0.1:40:200 --W 0.01:1:100 --AoverW 0:-20:100 \
    --shard "$K/$N" --out results/phase.csv

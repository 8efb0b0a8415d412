#!/bin/bash
# casimir scan as a Slurm job array: each array task runs one shard of the
# scan (points I, I + N, I + 2N, ... for task I of N), chosen from
# SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (less SLURM_ARRAY_TASK_MIN),
# so no --shard is needed and the tasks never talk to each other.
#
#   sbatch examples/scan-slurm.sbatch                 # submit
#   sbatch examples/scan-slurm.sbatch                 # again, after a time limit or a crash:
#                                                     # finished points are skipped, the others resumed
#   casimir merge "$OUT"                              # when all are done (or to see the progress)
#
# Each point checkpoints at window ends at most every --checkpoint-every
# seconds, and on SIGINT (sent below five minutes before the time limit)
# stops at the next interval and writes its checkpoint, so a task that hits
# its limit loses at most a few minutes.
#
# Cost of paper-force, measured on one core of this project's development
# machine (Xeon, event engine, `casimir bench`): 4.9·10⁵ collisions/s, that
# is 245 t0/s at L = 60 d (1 281 grains) and 140 t0/s at L = 80 d (2 306
# grains). The window-to-window spread of F·D/T0 measured at R = 20 d is 4.6
# (L = 60) and 5.2 (L = 80) with uncorrelated windows of 33.4 t0, so a 10%
# error of the mean force at R = 20 d (theory: F·D/T0 = 0.296 and 0.571)
# needs 2.4·10⁴ windows (8.0·10⁵ t0, 54 min) at L = 60 and 8.2·10³ windows
# (2.7·10⁵ t0, 33 min) at L = 80 per point. run.duration below gives every
# point the L = 60 length (95 min per L = 80 point): 87 points, about 108
# core-hours; with 32 tasks each runs 2–3 points, within --time.

#SBATCH --job-name=casimir-paper-force
#SBATCH --array=0-31
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=08:00:00
#SBATCH --signal=INT@300
#SBATCH --output=casimir-%A_%a.log

set -euo pipefail

CASIMIR=${CASIMIR:-casimir}
OUT=${OUT:-$HOME/casimir-scans/paper-force}

srun "$CASIMIR" scan --builtin paper-force --out "$OUT" \
    --set run.duration=801600 \
    --checkpoint-every 300

# On GPU nodes instead (one point's replicas run in one dispatch):
#   #SBATCH --gres=gpu:1
#   srun "$CASIMIR" scan --builtin paper-force --out "$OUT" \
#       --set run.engine=gpu --set run.replicas=64 --set run.duration=12525
# (check the GPU engine against the event engine first with
#  `casimir validate --preset paper-l60`).

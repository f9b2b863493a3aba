#!/usr/bin/env bash
# One part of a render split over a Slurm job array: task $SLURM_ARRAY_TASK_ID of
# $SLURM_ARRAY_TASK_COUNT renders its share of the samples into OUTDIR/part-<task>.exr.
#
#   sbatch --array=0-7 scripts/slurm/render-array.sh SCENE OUTDIR [pathwave render options...]
#
# The render options must include --spp (the whole render's samples) and are the same for every
# task. Each task checkpoints into OUTDIR/checkpoints/ and resumes from there when Slurm requeues
# it (preemption, node failure) or when it is resubmitted; Slurm's SIGTERM at the time limit
# makes pathwave checkpoint before it stops. scripts/slurm/merge.sh joins the parts.
#SBATCH --job-name=pathwave-part
#SBATCH --output=pathwave-part-%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=0-N scripts/slurm/render-array.sh SCENE OUTDIR [render options]" >&2
    exit 2
fi
: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array}"
: "${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array}"
scene=$1
outdir=$2
shift 2
pathwave=${PATHWAVE:-pathwave}
task=$SLURM_ARRAY_TASK_ID
# Arrays may start anywhere (--array=1-8): the part is the task's place in the array.
index=$((task - ${SLURM_ARRAY_TASK_MIN:-0}))

mkdir -p "$outdir/checkpoints"
checkpoint="$outdir/checkpoints/part-$task.exr"
resume=()
if [ -f "$checkpoint" ]; then
    resume=(--resume "$checkpoint")
fi
# exec: the signals Slurm sends reach pathwave itself.
exec "$pathwave" render "$scene" "$@" --part "$index/$SLURM_ARRAY_TASK_COUNT" \
    --checkpoint "$checkpoint" "${resume[@]}" --output "$outdir/part-$task.exr"

#!/usr/bin/env bash
# Joins the parts render-array.sh wrote into one image, bit for bit the image of one run; submit
# it to start when every task of the array has succeeded:
#
#   sbatch --dependency=afterok:<array job id> scripts/slurm/merge.sh OUTDIR MERGED.exr
#
# pathwave merge refuses parts of other scenes or settings and names any missing sample range.
#SBATCH --job-name=pathwave-merge
#SBATCH --output=pathwave-merge-%j.log
set -euo pipefail

if [ $# -ne 2 ]; then
    echo "usage: sbatch --dependency=afterok:JOB scripts/slurm/merge.sh OUTDIR MERGED.exr" >&2
    exit 2
fi
pathwave=${PATHWAVE:-pathwave}
shopt -s nullglob
parts=("$1"/part-*.exr)
if [ ${#parts[@]} -eq 0 ]; then
    echo "error: no parts in $1" >&2
    exit 1
fi
exec "$pathwave" merge "${parts[@]}" --output "$2"

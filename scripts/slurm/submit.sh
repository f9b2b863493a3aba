#!/usr/bin/env bash
# Submits a render split into PARTS array tasks and the merge that waits for them.
#
#   scripts/slurm/submit.sh PARTS SCENE OUTDIR MERGED.exr [pathwave render options, with --spp]
#
# Prints the two job ids. sbatch options (partition, time, GPUs) come from SBATCH_* variables,
# e.g. SBATCH_PARTITION=gpu SBATCH_TIMELIMIT=2:00:00 SBATCH_GRES=gpu:1.
set -euo pipefail

if [ $# -lt 4 ]; then
    echo "usage: scripts/slurm/submit.sh PARTS SCENE OUTDIR MERGED.exr [render options]" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
parts=$1 scene=$2 outdir=$3 merged=$4
shift 4
mkdir -p "$outdir"
array=$(sbatch --parsable --array="0-$((parts - 1))" --chdir="$PWD" \
    --output="$outdir/part-%a.log" "$here/render-array.sh" "$scene" "$outdir" "$@")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --chdir="$PWD" \
    --output="$outdir/merge.log" "$here/merge.sh" "$outdir" "$merged")
echo "array job $array, merge job ${merge%%;*}"

#!/bin/bash
# relMSE of each sampler at equal samples: the mean over seeds 1-4 of `pathwave diff`'s relative
# MSE (the mean of its three channels') of a render against a reference. BENCHMARKS.md's
# "Error per second" table at 64 spp came from:
#   scripts/sampler_relmse.sh ../shared/reference/cornell.gltf ../shared/reference/cornell_path_d8.exr path 64 256 256
#   scripts/sampler_relmse.sh ../shared/reference/sky.gltf ../shared/reference/sky_path_d8.exr path 64 256 256 \
#       --environment ../shared/reference/sky_env.exr
#   scripts/sampler_relmse.sh ../shared/reference/glass_mirror.gltf ../shared/reference/glass_mirror_path_d8.exr path 64 256 256
#   (the helmet: a reference of ours first, 4096 spp, independent, seed 99:
#    pathwave render DamagedHelmet.glb --spp 4096 --width 128 --height 128 --sampler independent \
#        --environment ../shared/reference/sky_env.exr --seed 99 -o helmet_ref.exr)
# usage: scripts/sampler_relmse.sh SCENE REFERENCE.exr INTEGRATOR SPP WIDTH HEIGHT [render options...]
set -euo pipefail
if [ $# -lt 6 ]; then
    sed -n 2,12p "$0"
    exit 2
fi
scene=$1 ref=$2 integrator=$3 spp=$4 width=$5 height=$6
shift 6
bin=${PATHWAVE:-target/release/pathwave}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for sampler in independent sobol zsobol; do
    total=0
    for seed in 1 2 3 4; do
        img=$out/$sampler-$seed.exr
        "$bin" render "$scene" --integrator "$integrator" --spp "$spp" --width "$width" \
            --height "$height" --seed "$seed" --sampler "$sampler" "$@" -o "$img" >/dev/null
        # `diff` exits 1 where a bound fails; none is given, so its figures are all we read.
        e=$("$bin" diff "$img" "$ref" | awk '/^relative MSE/ {print ($4 + $6 + $8) / 3}')
        total=$(python3 -c "print($total + $e)")
    done
    echo "$(basename "$scene") $integrator $spp spp $sampler: relMSE $(python3 -c "print('%.3e' % ($total / 4))")"
done

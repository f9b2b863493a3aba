#!/usr/bin/env bash
# Prints a checksum of the image of every integrator × GPU schedule (and the CPU reference) on a
# few scenes, so that a refactor can show its films byte-identical: run it before and after with
# the two builds and diff the output. Usage: scripts/film_checksums.sh [PATHWAVE_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/pathwave}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for scene in scenes/cornell.gltf tests/data/scenes/smooth_area.gltf tests/data/scenes/smooth_env.gltf; do
    for integrator in path light bdpt; do
        configs=("--backend cpu")
        for kernel in wavefront staged megakernel; do
            # bdpt has no megakernel on the GPU.
            [ "$integrator" = bdpt ] && [ "$kernel" = megakernel ] && continue
            configs+=("--backend vulkan --kernel $kernel")
        done
        for config in "${configs[@]}"; do
            # shellcheck disable=SC2086
            "$bin" render "$scene" --integrator "$integrator" $config --spp 4 --width 48 \
                --height 48 --seed 3 --output "$out/f.exr" 2>/dev/null
            # The image's checksum (the file also holds the wall time, which varies).
            sum=$("$bin" info "$out/f.exr" | sed -n 's/.*"image_sha256": "\(.\{16\}\).*/\1/p')
            echo "$sum  $scene $integrator $config"
        done
    done
done

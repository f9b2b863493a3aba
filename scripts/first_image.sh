#!/usr/bin/env bash
# The time to a first image, cold and warm, of one or more pathwave binaries, alternated:
#   scripts/first_image.sh ROUNDS BINARY...
# Each round renders the Cornell box (64x64, 1 spp) with path, light and bdpt: first cold (Mesa's
# shader cache and pathwave's cache in a fresh empty folder: MESA_SHADER_CACHE_DIR and
# XDG_CACHE_HOME), then warm (again, the same folder). Prints one line per render pair:
#   INTEGRATOR BINARY cold SECONDS warm SECONDS
# (process start to the file written, /usr/bin/time's elapsed seconds).
set -euo pipefail
rounds=$1
shift
scene="$(cd "$(dirname "$0")/.." && pwd)/scenes/cornell.gltf"
for _ in $(seq "$rounds"); do
    for integrator in path light bdpt; do
        for binary in "$@"; do
            dir=$(mktemp -d)
            for run in cold warm; do
                MESA_SHADER_CACHE_DIR=$dir XDG_CACHE_HOME=$dir /usr/bin/time -o "$dir/$run" -f %e \
                    "$binary" render "$scene" --integrator "$integrator" --spp 1 --width 64 \
                    --height 64 --output "$dir/image.png" >/dev/null 2>&1
            done
            echo "$integrator $binary cold $(cat "$dir/cold") warm $(cat "$dir/warm")"
            rm -rf "$dir"
        done
    done
done

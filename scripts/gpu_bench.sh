#!/usr/bin/env bash
# The GPU figures of issue 19 (item 6) in one run, for a machine lent for a few minutes: the
# devices, then `pathwave bench` of the Cornell box (path, light, bdpt; 1080p, where a GPU's
# million paths in flight fit) on our BVH and, where the device has them, on its ray queries,
# and one render to look at. Everything goes to OUT_DIR: a log, a summary and one JSON report
# per bench.
# It needs only a pathwave binary (built elsewhere: the machine may have no Rust) and a Vulkan
# driver. Usage: scripts/gpu_bench.sh PATHWAVE_BINARY OUT_DIR [SPP]
# (SPP: samples per pixel of each bench, 16 by default, and 16 × SPP for the render; 1 checks
# the script on lavapipe in about 3 minutes.)
set -uo pipefail
cd "$(dirname "$0")/.."
bin=$1
out=$2
spp=${3:-16}
mkdir -p "$out"
log="$out/gpu_bench.log"
"$bin" devices 2>&1 | tee "$log"
traversals=(bvh)
if "$bin" devices 2>/dev/null | grep -q "ray queries true"; then
    traversals+=(ray-query)
fi
for traversal in "${traversals[@]}"; do
    for integrator in path light bdpt; do
        echo "== cornell $integrator, --traversal $traversal" | tee -a "$log"
        "$bin" bench scenes/cornell.gltf --backend vulkan --integrator "$integrator" \
            --traversal "$traversal" --width 1920 --height 1080 --spp "$spp" --repeat 3 \
            --json "$out/cornell_${integrator}_${traversal}.json" 2>&1 | tee -a "$log"
    done
done
echo "== render" | tee -a "$log"
"$bin" render scenes/cornell.gltf --backend vulkan --spp $((16 * spp)) --width 1024 \
    --height 1024 --stats "$out/render.json" --output "$out/cornell.png" 2>&1 | tee -a "$log"
# The summary: each bench's heading and its samples and rays per second (the issue's goal is
# in rays: at least 1 G rays/s on the Cornell box on an H100).
echo "== summary" | tee -a "$log"
grep -h -A1 "^cornell .* renders each" "$log" | grep -v "^--" | tee -a "$out/summary.txt"

#!/usr/bin/env bash
# Re-runs every row of the table at the top of BENCHMARKS.md and keeps what each command prints
# or writes under bench-results/DATE/ (DATE: today, YYYY-MM-DD; a second run that day overwrites).
#   scripts/bench_all.sh [STEP...]
# STEP is one of the names below; without one, every step runs, in this order. A failing step
# stops the script (the steps before it have written their files).
#
# Step         command                                  rows of the table it remakes
# backends     cargo bench --bench backends             Backends: vulkan / cpu, vulkan / Mitsuba
#                                                       (path, light), M samples/s, the wavefront
#                                                       against staged, the megakernel and ray
#                                                       queries; on an AVX-512 host, the AVX-512
#                                                       row; Resolution (the bench prints the
#                                                       resolution rows after the rest)
# scene_size   cargo bench --bench scene_size           Scene size: vulkan / Mitsuba, vulkan / cpu
#                                                       (and the plot, scene_size.png)
# bdpt_pairs   pathwave bench SCENE --integrator bdpt   bdpt: vulkan / cpu, samples/s (PAIRS
#              --spp 16 --repeat 2, cpu then vulkan     alternated pairs per scene, 3 by default;
#                                                       one JSON report per render)
# bdpt         cargo bench --bench bdpt                 bdpt against path tracing at equal time
# ray_order    cargo bench --bench ray_order            Lanes of a subgroup
# bvh          cargo bench --bench bvh                  BVH build; CPU rays (criterion's own
#                                                       reports copied to criterion/)
# first_image  scripts/first_image.sh 3 PATHWAVE        First image, cold and warm
# clean_clone  in a fresh clone of HEAD beside this     Clean clone: the set-up's first command;
#              one: the README's two set-up commands    the test suite (times in clean_clone.txt,
#                                                       the test output in clean_clone_test.txt)
#
# machine.txt records what the table's date, commit and machine columns need: the date, the
# commit (and whether the tree had changes), the CPU, its core count and whether it has AVX-512,
# the Vulkan devices and Mitsuba's version. The clean clone is of the commit, not of changes in
# the tree. Mitsuba's columns need its Python package (`pip install mitsuba`); the benches say
# so and go on without it.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
all=(backends scene_size bdpt_pairs bdpt ray_order bvh first_image clean_clone)
if [ $# -gt 0 ]; then steps=("$@"); else steps=("${all[@]}"); fi
for step in "${steps[@]}"; do
    case " ${all[*]} " in
        *" $step "*) ;;
        *) echo "unknown step: $step (steps: ${all[*]})" >&2; exit 2 ;;
    esac
done
out="$repo/bench-results/$(date +%Y-%m-%d)"
mkdir -p "$out"
pairs=${PAIRS:-3}
pathwave="$repo/target/release/pathwave"
clone_dir=
trap '[ -z "$clone_dir" ] || rm -rf "$clone_dir"' EXIT

machine() {
    {
        echo "date: $(date +%Y-%m-%d)"
        echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- || echo ' (with changes in the tree)')"
        echo "cpu: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)"
        echo "cores: $(nproc)"
        if grep -q avx512f /proc/cpuinfo; then echo "avx-512: yes"; else echo "avx-512: no"; fi
        echo "mitsuba: $(python3 -c 'import mitsuba; print(mitsuba.__version__)' 2>/dev/null || echo 'not installed')"
        echo "vulkan devices:"
        "$pathwave" devices 2>&1 || true
    } | tee "$out/machine.txt"
}

step_backends() {
    cargo bench --bench backends 2>&1 | tee "$out/backends.txt"
}

step_scene_size() {
    PATHWAVE_PLOT="$out/scene_size.png" cargo bench --bench scene_size 2>&1 | tee "$out/scene_size.txt"
}

step_bdpt_pairs() {
    local dir="$out/bdpt_pairs"
    mkdir -p "$dir"
    : > "$out/bdpt_pairs.txt"
    for scene in cornell lamp; do
        for i in $(seq "$pairs"); do
            for backend in cpu vulkan; do
                "$pathwave" bench "scenes/$scene.gltf" --integrator bdpt --spp 16 --repeat 2 \
                    --backend "$backend" --json "$dir/${scene}_${i}_${backend}.json" 2>&1 \
                    | tee -a "$out/bdpt_pairs.txt"
            done
        done
    done
    # Each pair's ratio, vulkan / cpu, from the reports' median samples per second.
    python3 - "$dir" "$pairs" <<'EOF' | tee -a "$out/bdpt_pairs.txt"
import json, sys
d, n = sys.argv[1], int(sys.argv[2])
rate = lambda f: json.load(open(f))["configurations"][0]["samples_per_second"]["median"]
for scene in ["cornell", "lamp"]:
    r = [rate(f"{d}/{scene}_{i}_vulkan.json") / rate(f"{d}/{scene}_{i}_cpu.json") for i in range(1, n + 1)]
    print(f"bdpt {scene}: vulkan / cpu per pair " + ", ".join(f"{x:.2f}" for x in r))
EOF
}

step_bdpt() {
    cargo bench --bench bdpt 2>&1 | tee "$out/bdpt.txt"
}

step_ray_order() {
    cargo bench --bench ray_order 2>&1 | tee "$out/ray_order.txt"
}

step_bvh() {
    cargo bench --bench bvh 2>&1 | tee "$out/bvh.txt"
    if [ -d target/criterion ]; then
        rm -rf "$out/criterion"
        cp -r target/criterion "$out/criterion"
    fi
}

step_first_image() {
    scripts/first_image.sh 3 "$pathwave" 2>&1 | tee "$out/first_image.txt"
}

step_clean_clone() {
    # Beside this clone, so that ../shared (the corpus tests' models) is the same folder.
    clone_dir=$(mktemp -d "$(dirname "$repo")/pathwave-clean-clone.XXXXXX")
    git clone --quiet "$repo" "$clone_dir"
    (
        cd "$clone_dir"
        unset CARGO_TARGET_DIR
        /usr/bin/time -f '%e' -o "$out/clean_clone_run.seconds" \
            cargo run --release -- render scenes/cornell.gltf --spp 64 --output cornell.png
        /usr/bin/time -f '%e' -o "$out/clean_clone_test.seconds" \
            cargo test --release 2>&1 | tee "$out/clean_clone_test.txt"
    )
    rm -rf "$clone_dir"
    clone_dir=
    {
        echo "first command (build, then render): $(cat "$out/clean_clone_run.seconds") s"
        echo "second command (build, then tests): $(cat "$out/clean_clone_test.seconds") s"
        echo "its build: $(grep -m1 'Finished' "$out/clean_clone_test.txt" || echo 'not found')"
    } | tee "$out/clean_clone.txt"
}

# The binary that machine.txt, bdpt_pairs and first_image run (the benches build their own).
cargo build --release
machine
for step in "${steps[@]}"; do
    echo "== $step" >&2
    "step_$step"
done
echo "results in $out" >&2

#!/usr/bin/env python3
"""Adaptive sampling against uniform sampling at equal relMSE: renders uniform curves at the
given spp and adaptive ones at the given thresholds, in alternated rounds (the fastest round of
each kept, for a machine that is not quiet), and prints for each uniform point the time the
adaptive curve takes to reach its relMSE (log-log between the two points that bracket it).
relMSE is `pathwave diff`'s, the mean of its three channels'. The same ratio in rays traced
(`--stats`) is printed beside it: a cost that a loaded machine leaves alone, though it leaves out
what the decisions and the smaller batches cost.

BENCHMARKS.md's "Adaptive sampling" table came from (the references are the efficiency bench's,
`pathwave bench --efficiency` caches them in target/efficiency/ under a hash of the scene):
  scripts/adaptive_efficiency.py helmet \\
      ../shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb \\
      target/efficiency/ref_DamagedHelmet_sky_128x128_d8_path_1024spp_seed1000003_0d0da99b2346.exr \\
      path 2 "8 16 32 64 128 256" "0.2 0.14 0.1 0.07 0.05 0.035 0.025 0.018" 1024 8 \\
      --environment ../shared/reference/sky_env.exr
  scripts/adaptive_efficiency.py lamp scenes/lamp.gltf \\
      target/efficiency/ref_lamp_128x128_d8_bdpt_1024spp_seed1000003_ac6c6966885f.exr \\
      bdpt 1 "16 32 64 128" "0.2 0.14 0.1 0.07 0.05" 1024 8

usage: adaptive_efficiency.py NAME SCENE REFERENCE.exr INTEGRATOR ROUNDS "SPP..." "THRESHOLD..."
       MAX_SPP MIN_SPP [render options...]   (PATHWAVE: the binary; BACKEND: default vulkan)
"""
import json
import math
import os
import subprocess
import sys
import tempfile


def render(binary, out, tag, scene, integrator, args, extra, reference):
    exr, stats = os.path.join(out, tag + ".exr"), os.path.join(out, tag + ".json")
    subprocess.run(
        [binary, "render", scene, "--integrator", integrator, "--width", "128", "--height",
         "128", "--backend", os.environ.get("BACKEND", "vulkan"), "--seed", "7", *args, *extra,
         "-o", exr, "--stats", stats],
        check=True, capture_output=True)
    diff = subprocess.run([binary, "diff", exr, reference], capture_output=True, text=True)
    line = next(l for l in diff.stdout.splitlines() if l.startswith("relative MSE")).split()
    error = (float(line[3]) + float(line[5]) + float(line[7])) / 3
    s = json.load(open(stats))
    spp = s["adaptive"]["mean_spp"] if s.get("adaptive") else s["spp"]
    # Rays traced: a cost that, unlike seconds, a loaded machine does not change.
    rays = s["rays_traced"]
    return spp, s["wall_seconds"], error, rays


def time_to(curve, target):
    """Seconds at which the (seconds, relMSE) curve reaches `target`, or None."""
    points = sorted(curve)
    for (t0, e0), (t1, e1) in zip(points, points[1:]):
        if e0 >= target >= e1 and e0 > e1:
            f = math.log(target / e0) / math.log(e1 / e0)
            return math.exp(math.log(t0) + f * math.log(t1 / t0))
    return None


def main():
    if len(sys.argv) < 10:
        sys.exit(__doc__)
    _, scene, reference, integrator, rounds, spps, thresholds, most, least = sys.argv[1:10]
    binary = os.environ.get("PATHWAVE", "target/release/pathwave")
    configs = [("u" + n, ["--spp", n]) for n in spps.split()] + [
        ("a" + t, ["--spp", most, "--adaptive", t, "--adaptive-min-spp", least])
        for t in thresholds.split()]
    best = {}
    with tempfile.TemporaryDirectory() as out:
        for _ in range(int(rounds)):
            for tag, args in configs:
                spp, seconds, error, rays = render(binary, out, tag, scene, integrator, args,
                                                   sys.argv[10:], reference)
                seconds = min(seconds, best.get(tag, (0, seconds))[1])
                best[tag] = (spp, seconds, error, rays)
    for tag, _ in configs:
        spp, seconds, error, rays = best[tag]
        print(f"{tag:8s} {spp:7.1f} spp  {seconds:7.3f} s  {rays / 1e6:8.2f} M rays  "
              f"relMSE {error:.3e}")
    adaptive = [best[t][1:3] for t, _ in configs if t.startswith("a")]
    adaptive_rays = [(best[t][3], best[t][2]) for t, _ in configs if t.startswith("a")]
    for tag, _ in configs:
        if tag.startswith("u"):
            _, seconds, error, rays = best[tag]
            t, r = time_to(adaptive, error), time_to(adaptive_rays, error)
            got = f"{t:.3f} s, adaptive / uniform {t / seconds:.2f}" if t else "not bracketed"
            if r:
                got += f"; in rays {r / rays:.2f}"
            print(f"relMSE {error:.3e} (uniform {tag[1:]} spp, {seconds:.3f} s): adaptive {got}")


if __name__ == "__main__":
    main()

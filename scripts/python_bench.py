#!/usr/bin/env python3
"""The Python package's figures for BENCHMARKS.md (issue 37), each against the CLI:

    python scripts/python_bench.py first [ROUNDS]      # 1st and 2nd render vs CLI cold/warm
    python scripts/python_bench.py turntable [ROUNDS]  # 100 renders, one Renderer vs 100 CLIs
    python scripts/python_bench.py overhead [ROUNDS]   # the Python call around a render
    python scripts/python_bench.py denoise             # relMSE at 16 spp, before/after OIDN
    python scripts/python_bench.py leak                # resident memory over 200 renders

`first`: Cornell 64x64, 1 spp, path: a fresh process renders twice from one Renderer, with
Mesa's shader cache and pathwave's pipeline cache in an empty folder (cold), then again with
the same folder (warm); the CLI (`pathwave render`, process start to file) the same way, as
scripts/first_image.sh does. `turntable`: DamagedHelmet (../shared/gltf-samples), 128x128, 16
spp, 16 cameras around it, 100 renders from one Renderer (after one render to warm up), against
100 `pathwave render` processes of the same size (warm caches). `overhead`: Cornell 64x64 16
spp from one Renderer: the call's wall time against the render's own (`stats["wall_seconds"]`)
and against the CLI's `wall_seconds` for the same render (`--compile optimised`: the
kernels Python compiles). Prints min and median of ROUNDS.
`denoise`: relative MSE against a 4096 spp render (128x128, path, another seed) of a 16 spp
render before and after `Image.denoise()` (pyoidn), Cornell and DamagedHelmet.
The CLI is PATHWAVE_BIN or target/release/pathwave.
"""

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CLI = os.environ.get("PATHWAVE_BIN", str(REPO / "target/release/pathwave"))
CORNELL = str(REPO / "scenes/cornell.gltf")
HELMET = str(REPO.parent / "shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb")
if not Path(HELMET).exists():
    HELMET = "/work/shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"

TWO_RENDERS = """
import time, json, sys
t0 = time.perf_counter()
import pathwave
t1 = time.perf_counter()
r = pathwave.Renderer(pathwave.load(sys.argv[1]))
t2 = time.perf_counter()
a = r.render(spp=1, width=64, height=64, aovs=())
t3 = time.perf_counter()
b = r.render(spp=1, width=64, height=64, aovs=())
t4 = time.perf_counter()
a.save(sys.argv[2])
print(json.dumps(dict(import_s=t1 - t0, renderer_s=t2 - t1, first_s=t3 - t2, second_s=t4 - t3,
                      second_compile=b.stats["gpu"]["compile_seconds"],
                      second_upload=b.stats["gpu"]["upload_seconds"])))
"""


def env_with(cache):
    return dict(os.environ, MESA_SHADER_CACHE_DIR=cache, XDG_CACHE_HOME=cache)


def summary(name, values):
    return f"{name}: min {min(values):.3f} s, median {statistics.median(values):.3f} s (n={len(values)})"


def first(rounds):
    py = {k: [] for k in ["cold process", "cold first", "cold second", "warm process",
                          "warm first", "warm second"]}
    cli = {"cold": [], "warm": []}
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as d:
            for run in ["cold", "warm"]:
                t = time.perf_counter()
                out = subprocess.run([sys.executable, "-c", TWO_RENDERS, CORNELL, f"{d}/p.png"],
                                     env=env_with(d), capture_output=True, text=True, check=True)
                py[f"{run} process"].append(time.perf_counter() - t)
                f = json.loads(out.stdout)
                assert f["second_compile"] == 0 and f["second_upload"] == 0, f
                py[f"{run} first"].append(f["first_s"])
                py[f"{run} second"].append(f["second_s"])
        with tempfile.TemporaryDirectory() as d:
            for run in ["cold", "warm"]:
                t = time.perf_counter()
                subprocess.run([CLI, "render", CORNELL, "--spp", "1", "--width", "64",
                                "--height", "64", "--output", f"{d}/c.png"], env=env_with(d),
                               capture_output=True, check=True)
                cli[run].append(time.perf_counter() - t)
    for k, v in py.items():
        print(summary(f"python {k}", v))
    for k, v in cli.items():
        print(summary(f"cli {k}", v))


def cameras(scene, n=16):
    import pathwave
    lo, hi = scene.bounds
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    radius = 1.4 * max(b - a for a, b in zip(lo, hi))
    return [pathwave.Camera.look_at((c[0] + radius * math.sin(2 * math.pi * i / n), c[1],
                                     c[2] + radius * math.cos(2 * math.pi * i / n)), c)
            for i in range(n)]


def turntable(rounds):
    import pathwave
    py, cli = [], []
    for _ in range(rounds):
        t = time.perf_counter()
        scene = pathwave.load(HELMET)
        cams = cameras(scene)
        r = pathwave.Renderer(scene)
        setup = time.perf_counter() - t
        r.render(spp=16, width=128, height=128, aovs=(), camera=cams[0])  # warm-up
        t = time.perf_counter()
        for i in range(100):
            r.render(spp=16, width=128, height=128, aovs=(), camera=cams[i % 16])
        py.append(time.perf_counter() - t)
        print(f"python: set-up {setup:.2f} s, 100 renders {py[-1]:.2f} s", flush=True)
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([CLI, "render", HELMET, "--spp", "16", "--width", "128", "--height",
                            "128", "--output", f"{d}/h.exr"], capture_output=True, check=True)
            t = time.perf_counter()
            for i in range(100):
                subprocess.run([CLI, "render", HELMET, "--spp", "16", "--width", "128",
                                "--height", "128", "--seed", str(i), "--output", f"{d}/h.exr"],
                               capture_output=True, check=True)
            cli.append(time.perf_counter() - t)
        print(f"cli: 100 processes {cli[-1]:.2f} s", flush=True)
    print(summary("python 100 renders", py))
    print(summary("cli 100 processes", cli))
    print(f"python / cli (medians): {statistics.median(py) / statistics.median(cli):.3f}")


def overhead(rounds):
    import pathwave
    r = pathwave.Renderer(pathwave.load(CORNELL))
    r.render(spp=16, width=64, height=64, aovs=())
    calls, inside, cli = [], [], []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(rounds):  # alternated, so that a change of load hits both
            for _ in range(20):
                t = time.perf_counter()
                img = r.render(spp=16, width=64, height=64, aovs=())
                calls.append(time.perf_counter() - t)
                inside.append(img.stats["wall_seconds"])
            for _ in range(5):
                # Optimised kernels, as Python's (the CLI compiles this size quickly by default).
                subprocess.run([CLI, "render", CORNELL, "--spp", "16", "--width", "64",
                                "--height", "64", "--compile", "optimised", "--output",
                                f"{d}/c.exr", "--stats", f"{d}/s.json"],
                               capture_output=True, check=True)
                cli.append(json.loads(Path(f"{d}/s.json").read_text())["wall_seconds"])
    around = [c - i for c, i in zip(calls, inside)]
    print(summary("python call", calls))
    print(summary("its render (stats wall_seconds)", inside))
    print(summary("around the render", around))
    print(summary("cli render (stats wall_seconds)", cli))
    med = statistics.median
    print(f"overhead around the render: {100 * med(around) / med(calls):.2f}% of the call; "
          f"call / CLI's render: {med(calls) / med(cli):.3f} (min / min {min(calls) / min(cli):.3f})")


def denoise(_rounds):
    import pathwave
    for name, path in [("cornell", CORNELL), ("DamagedHelmet", HELMET)]:
        r = pathwave.Renderer(pathwave.load(path))
        ref = r.render(spp=4096, width=128, height=128, seed=100, aovs=())
        noisy = r.render(spp=16, width=128, height=128, seed=1, aovs=("albedo", "normal"))
        before = sum(pathwave.compare(noisy, ref).relative_mse) / 3
        for aovs in (True, False):
            t = time.perf_counter()
            clean = noisy.denoise(aovs=aovs)
            took = time.perf_counter() - t
            after = sum(pathwave.compare(clean, ref).relative_mse) / 3
            print(f"{name}: relMSE at 16 spp {before:.3e}, denoised (aovs={aovs}) {after:.3e} "
                  f"({before / after:.2f}x lower; the denoiser took {took:.2f} s)")


def leak(_rounds):
    import pathwave

    def rss():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    for backend in ["vulkan", "cpu"]:
        r = pathwave.Renderer(pathwave.load(CORNELL), backend=backend)
        for _ in range(10):
            r.render(spp=1, width=32, height=32)
        a = rss()
        for i in range(190):
            img = r.render(spp=1, width=32, height=32, seed=i % 7)
            img.rgb, img.aov("albedo"), img.stats, img.sums
        b = rss()
        print(f"{backend}: resident after 10 renders {a / 2**20:.1f} MiB, after 200 "
              f"{b / 2**20:.1f} MiB ({100 * (b / a - 1):+.2f}%)")


if __name__ == "__main__":
    what = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    {"first": first, "turntable": turntable, "overhead": overhead, "denoise": denoise,
     "leak": leak}[what](n)

"""pathwave from Python in three steps: render the Cornell box to a numpy array, compare it
with the Mitsuba 3 reference in tests/data/reference, and render a small turntable of
another scene from one Renderer (which compiles and uploads once).

    python examples/python/tour.py [OUTPUT_FOLDER]

PATHWAVE_EXAMPLE_SMALL=1 makes every image small (CI runs it so).
"""

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

import pathwave

REPO = Path(__file__).resolve().parents[2]
SMALL = os.environ.get("PATHWAVE_EXAMPLE_SMALL") == "1"


def render_cornell(out: Path) -> pathwave.Image:
    scene = pathwave.load(REPO / "tests/data/reference/cornell.gltf")
    size, spp = (64, 64) if SMALL else (128, 256)
    renderer = pathwave.Renderer(scene)
    img = renderer.render(spp=spp, width=size, height=size, seed=1, variance=True, batches=16)
    print(f"cornell: {img.rgb.shape} {img.rgb.dtype} on {renderer.backend}, "
          f"mean {img.rgb.mean():.4f}, {img.stats['wall_seconds']:.2f} s")
    img.save(out / "cornell.exr")
    img.save(out / "cornell.png")
    return img


def compare_with_mitsuba(img: pathwave.Image) -> None:
    ref = pathwave.read(REPO / "tests/data/reference/cornell_path_d8.exr").rgb
    var = pathwave.read(REPO / "tests/data/reference/cornell_path_d8_var.exr").rgb
    k = ref.shape[0] // img.height  # box-filter the 256x256 reference down to the render's size
    ref = ref.reshape(img.height, k, img.width, k, 3).mean(axis=(1, 3))
    var = var.reshape(img.height, k, img.width, k, 3).mean(axis=(1, 3)) / (k * k)
    report = pathwave.compare(img, ref, var, candidate_variance=img, reference_batches=16,
                              max_mean_err=0.01, max_block_err=0.05 if not SMALL else 0.1,
                              max_outside=1e-3)
    print("compare:", "passed" if report else "FAILED", "mean ratio",
          ", ".join(f"{r:.4f}" for r in report.mean_ratio))
    print(report)


def turntable(out: Path, frames: int) -> None:
    scene = pathwave.load(REPO / "tests/data/scenes/materials.gltf")
    (lo, hi) = scene.bounds
    center = [(a + b) / 2 for a, b in zip(lo, hi)]
    radius = 1.6 * max(b - a for a, b in zip(lo, hi))
    renderer = pathwave.Renderer(scene)
    size, spp = (32, 4) if SMALL else (128, 16)
    start = time.perf_counter()
    for i in range(frames):
        angle = 2 * math.pi * i / frames
        eye = (center[0] + radius * math.sin(angle), center[1] + 0.3 * radius,
               center[2] + radius * math.cos(angle))
        camera = pathwave.Camera.look_at(eye, center, fov_y_degrees=40)
        img = renderer.render(camera=camera, spp=spp, width=size, height=size, aovs=())
        img.save(out / f"turntable_{i:02d}.png")
    took = time.perf_counter() - start
    print(f"turntable: {frames} frames of {size}x{size} at {spp} spp in {took:.2f} s")


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "tour-output")
    out.mkdir(parents=True, exist_ok=True)
    img = render_cornell(out)
    compare_with_mitsuba(img)
    turntable(out, 4 if SMALL else 16)
    assert np.isfinite(img.rgb).all()


if __name__ == "__main__":
    main()

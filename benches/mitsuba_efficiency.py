#!/usr/bin/env python3
"""Renders Mitsuba 3 (the peer, `llvm_ad_rgb` by default) at doubling samples per pixel for the
error-per-second bench (`pathwave bench --efficiency`, `cargo bench --bench efficiency`).

    python3 benches/mitsuba_efficiency.py SCENE.gltf --integrator path|ptracer
        --samplers independent,stratified,multijitter,ldsampler --width W --height H
        [--max-depth D] [--budget SECONDS] [--variant V] --out DIR

For each sampler: renders at 1, 2, 4, ... samples per pixel, each one timed alone (a render of
N samples is how the peer makes an image of N samples) with `dr.sync_thread()` before the
clock stops, so no kernel's tail reaches the next timing. Dr.Jit builds kernels per sample
count in places (measured here: `ptracer` with the independent sampler took 0.91 s for its
first 4-sample render and 0.17 s for its second; stratified 0.67 s and 0.14 s; `path` with
the independent sampler does not), so every count is rendered once untimed, with another
seed, just before its timed render. A sampler that rounds the count (stratified and
multijitter to squares, ldsampler to powers of two) is recorded at the count it rendered, and
the next count asked for is twice that. The next count is not rendered where its predicted time (the
last one's, scaled by the counts) passes the budget. Each image is written as
DIR/SAMPLER_SPP.exr; one JSON line lists them with their seconds. pathwave reads the images and
measures their error against its reference.

The scene reaches Mitsuba through tests/data/reference/mitsuba_reference.py, which converts
Lambertian materials, smooth solid glass and white perfect mirrors and nothing else: a scene
with any other material is refused (the reason on the last line of stderr) with exit status 3,
as benches/mitsuba_render.py refuses it.
The JSON is the last line of stdout that holds `{"variant"` (Mitsuba's warnings go to stdout too).
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
import mitsuba_render  # noqa: E402  (the translator and its refusal of unlike materials)

translator = mitsuba_render.translator


def curve(mi, dr, d, sampler, args):
    """One sampler's renders: a list of {spp, seconds, file}."""
    d = dict(d)
    d["sensor"] = dict(d["sensor"])
    d["sensor"]["sampler"] = {"type": sampler, "sample_count": 1}
    scene = mi.load_dict(d)
    count = lambda: scene.sensors()[0].sampler().sample_count()  # noqa: E731

    def render(spp, seed):
        t = time.perf_counter()
        img = mi.render(scene, spp=spp, seed=seed)
        dr.eval(img)
        dr.sync_thread()
        return img, time.perf_counter() - t

    points, seen, spp, last = [], set(), 1, None
    while spp <= 1 << 16:
        if last is not None and last["seconds"] * spp / last["spp"] > args.budget:
            break
        render(spp, 10_000 + spp)
        img, seconds = render(spp, spp)
        n = count()
        if n not in seen:
            seen.add(n)
            path = os.path.join(args.out, f"{sampler}_{n}.exr")
            mi.Bitmap(img).write(path)
            last = {"spp": n, "seconds": seconds, "file": path}
            points.append(last)
        spp = 2 * max(n, spp)
    return points


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scene")
    p.add_argument("--integrator", default="path", choices=["path", "ptracer"])
    p.add_argument("--samplers", default="independent,stratified,multijitter,ldsampler")
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--height", type=int, default=128)
    p.add_argument("--max-depth", type=int, default=8)
    p.add_argument("--budget", type=float, default=8.0)
    p.add_argument("--variant", default="llvm_ad_rgb")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    try:
        mitsuba_render.refuse_unlike_materials(args.scene)
    except SystemExit as refusal:  # not comparable: exit status 3, the reason on stderr
        print(refusal.code, file=sys.stderr)
        sys.exit(3)
    if args.variant.startswith("llvm"):
        translator.choose_llvm_library()
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    os.makedirs(args.out, exist_ok=True)
    curves = []
    with tempfile.TemporaryDirectory() as folder:
        d, _ = translator.gltf_to_mitsuba(
            args.scene, args.width, args.height, args.integrator, args.max_depth, folder
        )
        for sampler in args.samplers.split(","):
            try:
                curves.append({"sampler": sampler, "points": curve(mi, dr, d, sampler, args)})
            except Exception as e:  # one sampler's failure is reported, the others still run
                curves.append({"sampler": sampler, "points": [], "error": str(e)})
    # Mitsuba's warnings end with a colour reset that would otherwise open the JSON's line.
    sys.stdout.write("\n")
    print(json.dumps({
        "variant": args.variant,
        "mitsuba": mi.__version__,
        "integrator": args.integrator,
        "curves": curves,
    }))


if __name__ == "__main__":
    main()

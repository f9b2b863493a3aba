#!/usr/bin/env python3
"""Times Mitsuba 3 (the peer, `llvm_ad_rgb` by default) on a glTF scene of pathwave's kind.

    python3 benches/mitsuba_render.py SCENE.gltf|SCENE.glb --integrator path|ptracer --spp N
        --width W --height H [--max-depth D] [--repeat R] [--variant V] [--output IMG.exr]

The scene goes to Mitsuba through tests/data/reference/mitsuba_reference.py (the translator
that makes the test references, with pathwave's conventions: meshes, Lambertian materials,
emission, punctual lights, the camera). That translator converts Lambertian materials, smooth
solid glass and white perfect mirrors exactly as pathwave shades them, and nothing else, so a
scene with any other material (rough or coloured metal, textures, ...) is refused here: it would
time another scene. Prints one JSON
line: the median, minimum and maximum samples per second over R warm renders (a first render
compiles Dr.Jit's kernels and is not timed), the load seconds and the triangle count.

Needs `pip install mitsuba`; the llvm variants need libLLVM 16 or newer (Debian: libllvm19),
which the translator's choose_llvm_library finds when DRJIT_LIBLLVM_PATH is unset.
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "data", "reference"))
import mitsuba_reference as translator  # noqa: E402


def refuse_unlike_materials(path):
    """Exits where the translator cannot convert a material exactly (translator.mitsuba_bsdf),
    or a primitive has none (glTF's default material is a rough metal)."""
    gltf, _ = translator.read_gltf(path)
    for i, m in enumerate(gltf.get("materials", [])):
        try:
            translator.mitsuba_bsdf(m, f"material {i} '{m.get('name', '')}'")
        except translator.Unsupported as e:
            sys.exit(f"{path}: {e}")
    for mesh in gltf.get("meshes", []):
        if any("material" not in prim for prim in mesh.get("primitives", [])):
            sys.exit(f"{path}: mesh '{mesh.get('name', '?')}' has a primitive without a material "
                     "(glTF's default is a rough metal, which the translator does not convert)")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scene")
    p.add_argument("--integrator", default="path", choices=["path", "ptracer"])
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--height", type=int, default=256)
    p.add_argument("--max-depth", type=int, default=8)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--variant", default="llvm_ad_rgb")
    p.add_argument("--output")
    args = p.parse_args()
    refuse_unlike_materials(args.scene)
    if args.variant.startswith("llvm"):
        translator.choose_llvm_library()
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        d, info = translator.gltf_to_mitsuba(
            args.scene, args.width, args.height, args.integrator, args.max_depth, folder
        )
        scene = mi.load_dict(d)
        load = time.perf_counter() - t0

    def render():
        t = time.perf_counter()
        img = mi.render(scene, spp=args.spp)
        dr.eval(img)
        dr.sync_thread()
        return img, time.perf_counter() - t

    img, first = render()
    times = [render()[1] for _ in range(args.repeat)]
    if args.output:
        mi.Bitmap(img).write(args.output)
    samples = args.width * args.height * args.spp
    rates = sorted(samples / t for t in times)
    print(json.dumps({
        "variant": args.variant,
        "integrator": args.integrator,
        "triangles": sum(m["triangles"] for m in info["meshes"]),
        "load_seconds": load,
        "first_render_seconds": first,
        "samples_per_second": statistics.median(rates),
        "min": rates[0],
        "max": rates[-1],
    }))


if __name__ == "__main__":
    main()

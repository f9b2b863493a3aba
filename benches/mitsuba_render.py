#!/usr/bin/env python3
"""Times Mitsuba 3 (the peer, `llvm_ad_rgb` by default) on a glTF scene of pathwave's kind:
triangle meshes with Lambertian materials (baseColorFactor), emissive surfaces
(emissiveFactor x KHR_materials_emissive_strength) and a perspective camera node.

    python3 benches/mitsuba_render.py SCENE.gltf --integrator path|ptracer --spp N
        --width W --height H [--max-depth D] [--repeat R] [--variant V] [--output IMG.exr]

Prints one JSON line: the median, minimum and maximum samples per second over R warm renders
(a first render compiles Dr.Jit's kernels and is not timed), the load seconds and the
triangle count. The conventions are those of ../shared/reference/README.md: one-sided surfaces
(black from behind), box filter, max_depth in segments from the camera, Russian roulette from
depth 5. The meshes go to Mitsuba as binary PLY files in a temporary folder (with smooth
normals where the glTF has NORMAL, face normals otherwise). Textures and other materials are
not translated: scenes that use them are refused.

Needs `pip install mitsuba`; the llvm variants need libLLVM (Debian: libllvm19, found through
DRJIT_LIBLLVM_PATH, which this script sets to Debian's path when unset).
"""
import argparse
import base64
import json
import math
import os
import statistics
import struct
import sys
import tempfile
import time

DEBIAN_LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"

COMPONENT = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_gltf(path):
    """The JSON and the binary chunk (None for .gltf) of a .gltf or .glb file."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        return json.loads(data), None
    length, kind = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20 : 20 + length])
    rest = 20 + length
    binary = None
    if rest + 8 <= len(data):
        blen, _ = struct.unpack_from("<II", data, rest)
        binary = data[rest + 8 : rest + 8 + blen]
    return gltf, binary


def load_buffers(gltf, folder, binary):
    out = []
    for b in gltf["buffers"]:
        uri = b.get("uri")
        if uri is None:
            out.append(binary)
            continue
        if uri.startswith("data:"):
            out.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            with open(os.path.join(folder, uri), "rb") as f:
                out.append(f.read())
    return out


def accessor(gltf, buffers, index):
    a = gltf["accessors"][index]
    view = gltf["bufferViews"][a["bufferView"]]
    fmt = COMPONENT[a["componentType"]]
    n = WIDTH[a["type"]]
    size = struct.calcsize(fmt)
    stride = view.get("byteStride", size * n)
    base = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    data = buffers[view["buffer"]]
    return [
        struct.unpack_from("<" + fmt * n, data, base + i * stride) for i in range(a["count"])
    ]


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def node_matrix(node):
    if "matrix" in node:
        m = node["matrix"]  # column-major
        return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    t = node.get("translation", [0, 0, 0])
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    s = node.get("scale", [1, 1, 1])
    r = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return [
        [r[0][0] * s[0], r[0][1] * s[1], r[0][2] * s[2], t[0]],
        [r[1][0] * s[0], r[1][1] * s[1], r[1][2] * s[2], t[1]],
        [r[2][0] * s[0], r[2][1] * s[1], r[2][2] * s[2], t[2]],
        [0, 0, 0, 1],
    ]


def transform(m, p, w):
    return [sum(m[i][k] * p[k] for k in range(3)) + m[i][3] * w for i in range(3)]


def walk(gltf):
    """(node, world matrix) of every node in the default scene."""
    identity = [[float(i == j) for j in range(4)] for i in range(4)]
    scene = gltf["scenes"][gltf.get("scene", 0)]
    stack = [(n, identity) for n in scene["nodes"]]
    while stack:
        i, parent = stack.pop()
        node = gltf["nodes"][i]
        world = mat_mul(parent, node_matrix(node))
        yield node, world
        stack.extend((c, world) for c in node.get("children", []))


def write_ply(path, positions, normals, faces):
    with open(path, "wb") as f:
        header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(positions)}"]
        header += ["property float x", "property float y", "property float z"]
        if normals:
            header += ["property float nx", "property float ny", "property float nz"]
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
        f.write(("\n".join(header) + "\nend_header\n").encode())
        for i, p in enumerate(positions):
            f.write(struct.pack("<3f", *p))
            if normals:
                f.write(struct.pack("<3f", *normals[i]))
        for a, b, c in faces:
            f.write(struct.pack("<B3i", 3, a, b, c))


def scene_dict(path, args, folder):
    gltf, binary = read_gltf(path)
    buffers = load_buffers(gltf, os.path.dirname(path), binary)
    scene = {"type": "scene"}
    triangles = 0
    camera = None
    for node, world in walk(gltf):
        if "camera" in node and camera is None:
            cam = gltf["cameras"][node["camera"]]["perspective"]
            # glTF looks down local -Z with +X right; Mitsuba down +Z with +X left.
            flip = [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]]
            camera = (mat_mul(world, flip), math.degrees(cam["yfov"]))
        if "mesh" not in node:
            continue
        for k, prim in enumerate(gltf["meshes"][node["mesh"]]["primitives"]):
            if prim.get("mode", 4) != 4:
                continue
            pos = [transform(world, p, 1) for p in accessor(gltf, buffers, prim["attributes"]["POSITION"])]
            nor = None
            if "NORMAL" in prim["attributes"]:
                nor = [transform(world, n, 0) for n in accessor(gltf, buffers, prim["attributes"]["NORMAL"])]
                nor = [[c / max(1e-20, math.sqrt(sum(x * x for x in n))) for c in n] for n in nor]
            if "indices" in prim:
                idx = [i[0] for i in accessor(gltf, buffers, prim["indices"])]
            else:
                idx = list(range(len(pos)))
            faces = [tuple(idx[i : i + 3]) for i in range(0, len(idx) - 2, 3)]
            triangles += len(faces)
            mat = gltf["materials"][prim["material"]] if "material" in prim else {}
            pbr = mat.get("pbrMetallicRoughness", {})
            if "baseColorTexture" in pbr or pbr.get("metallicFactor", 1.0) > 0:
                sys.exit(f"{path}: only Lambertian materials are translated to Mitsuba")
            base = pbr.get("baseColorFactor", [1, 1, 1, 1])[:3]
            strength = mat.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1)
            emissive = [e * strength for e in mat.get("emissiveFactor", [0, 0, 0])]
            ply = os.path.join(folder, f"mesh{len(scene)}_{k}.ply")
            write_ply(ply, pos, nor, faces)
            shape = {
                "type": "ply",
                "filename": ply,
                "face_normals": nor is None,
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": base}},
            }
            if any(e > 0 for e in emissive):
                shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": emissive}}
            scene[f"shape{len(scene)}"] = shape
    if camera is None:
        sys.exit(f"{path}: no camera node")
    import mitsuba as mi

    to_world, fov = camera
    scene["sensor"] = {
        "type": "perspective",
        "fov": fov,
        "fov_axis": "y",
        "to_world": mi.ScalarTransform4f(to_world),
        "film": {
            "type": "hdrfilm",
            "width": args.width,
            "height": args.height,
            "rfilter": {"type": "box"},
            "pixel_format": "rgb",
        },
        "sampler": {"type": "independent", "sample_count": args.spp},
    }
    scene["integrator"] = {"type": args.integrator, "max_depth": args.max_depth, "rr_depth": 5}
    return scene, triangles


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
    if args.variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ:
        if os.path.exists(DEBIAN_LLVM):
            os.environ["DRJIT_LIBLLVM_PATH"] = DEBIAN_LLVM
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        d, triangles = scene_dict(args.scene, args, folder)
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
        "triangles": triangles,
        "load_seconds": load,
        "first_render_seconds": first,
        "samples_per_second": statistics.median(rates),
        "min": rates[0],
        "max": rates[-1],
    }))


if __name__ == "__main__":
    main()

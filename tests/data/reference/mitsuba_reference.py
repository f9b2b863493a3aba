#!/usr/bin/env python3
"""Render a Mitsuba 3 reference image of a small glTF 2.0 scene, with pathwave's conventions.

Supported glTF: a .gltf JSON file whose buffers are embedded base64 data URIs or external files
next to it, or a .glb; triangle-list mesh primitives (mode 4) with POSITION, optional NORMAL and optional
indices; node translation/rotation/scale or matrix and the node hierarchy; one perspective camera.

Conventions (they must match pathwave's):
- Camera: the glTF camera looks down its local -Z with +Y up; `yfov` (radians) is the vertical
  field of view. Mitsuba's perspective sensor looks down its local +Z (local +X is image left), so
  its to_world is the camera node's world matrix times diag(-1, 1, -1). fov_axis 'y', box filter,
  hdrfilm rgb. Row 0 of the image is the top.
- Surfaces are one-sided, counter-clockwise = front (for a node whose world matrix has a negative
  determinant the indices are reversed, per the glTF spec).
- Materials, as pathwave shades them (src/bsdf/mod.rs), and nothing else (`mitsuba_bsdf`: any
  other material is refused with the reason, never approximated):
  - Lambertian (pathwave's convention: metallic 0, roughness 1, no transmission): Mitsuba
    `diffuse`, reflectance = baseColorFactor.rgb; black from behind, and the shape still occludes.
  - Smooth glass (metallic 0, roughness 0, KHR_materials_transmission 1, a solid body:
    KHR_materials_volume thicknessFactor > 0 and no attenuation): Mitsuba `dielectric`, int_ior
    = KHR_materials_ior (1.5 without it), ext_ior 1 (the front side is outside), exact Fresnel
    equations on both, radiance scaled by 1/eta^2 across the interface on both;
    specular_transmittance = baseColorFactor.rgb (pathwave tints the refracted light by it and
    not the reflected).
  - A perfect mirror (metallic 1, roughness 0, baseColorFactor.rgb = 1): Mitsuba `conductor`
    with material 'none' (reflectance 1). pathwave's smooth metal is Schlick with F0 = base
    colour, which is 1 at every angle only for a white base: any other base colour is refused.
  Refused besides: textures, alphaMode other than OPAQUE, doubleSided on an opaque material,
  emission on a specular one, material extensions other than the four above, rough or partly
  metallic or partly transmissive materials, thin-walled or absorbing glass, primitives without
  a material (glTF's default is a rough metal).
- Emission: emissiveFactor x KHR_materials_emissive_strength.emissiveStrength -> an `area`
  emitter on that mesh (front side only).
- NORMAL, when present, becomes Mitsuba's interpolated (shading) vertex normals; without NORMAL the
  mesh is flat shaded (face_normals = True). Meshes are written, already in world space, to
  temporary binary PLY files.
- KHR_lights_punctual: a point light becomes Mitsuba's `point` (intensity = color x intensity,
  W/sr), a directional light `directional` (irradiance = color x intensity, W/m^2, along the
  node's -Z); spot lights are refused (Mitsuba's `spot` falls off differently from glTF's).
- No emissive material or light in the scene: a `constant` environment of radiance 1 lights it;
  otherwise the background is black.
- max_depth is Mitsuba's (path segments from the camera; 1 = emitters seen directly); Russian
  roulette from Mitsuba's default rr_depth 5.

Output: OUT.exr (mean of P passes, linear RGB float32), OUT_var.exr (per-pixel variance of that
mean: the sample variance between passes / P) and OUT.json (settings and statistics).

Example:
  python3 tests/data/reference/mitsuba_reference.py tests/data/scenes/smooth_area.gltf \
      --integrator path --max-depth 8 --spp 16384 --passes 16 --width 64 --height 64 \
      --out tests/data/reference/smooth_area_path_d8
"""

import argparse
import base64
import json
import math
import os
import shlex
import struct
import sys
import tempfile
import time

import numpy as np

COMPONENT_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
                    5125: np.uint32, 5126: np.float32}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


# ---------------------------------------------------------------------------------------------
# glTF loading

def read_gltf(path):
    """The JSON of a .gltf or .glb file, and the .glb's binary chunk (None for .gltf)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        return json.loads(data), None
    length, _ = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20 : 20 + length])
    rest = 20 + length
    binary = None
    if rest + 8 <= len(data):
        blen, _ = struct.unpack_from("<II", data, rest)
        binary = data[rest + 8 : rest + 8 + blen]
    return gltf, binary


def load_buffers(gltf, base_dir, binary=None):
    out = []
    for buf in gltf["buffers"]:
        uri = buf.get("uri")
        if uri is None:  # a .glb's own chunk
            out.append(binary[: buf["byteLength"]])
            continue
        if uri.startswith("data:"):
            data = base64.b64decode(uri.split(",", 1)[1])
        else:
            with open(os.path.join(base_dir, uri), "rb") as f:
                data = f.read()
        out.append(data[: buf["byteLength"]])
    return out


def read_accessor(gltf, buffers, index):
    acc = gltf["accessors"][index]
    if "sparse" in acc:
        raise NotImplementedError("sparse accessors")
    view = gltf["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(COMPONENT_DTYPES[acc["componentType"]]).newbyteorder("<")
    ncomp = TYPE_SIZES[acc["type"]]
    count = acc["count"]
    data = buffers[view["buffer"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    elem_size = dtype.itemsize * ncomp
    stride = view.get("byteStride", elem_size) or elem_size
    if stride == elem_size:
        arr = np.frombuffer(data, dtype=dtype, count=count * ncomp, offset=start)
    else:
        rows = [np.frombuffer(data, dtype=dtype, count=ncomp, offset=start + i * stride)
                for i in range(count)]
        arr = np.concatenate(rows)
    return arr.reshape(count, ncomp) if ncomp > 1 else arr.copy()


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def node_local_matrix(node):
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
    t = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
    q = np.array(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64)
    s = np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
    q = q / np.linalg.norm(q)
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(q) @ np.diag(s)
    m[:3, 3] = t
    return m


def walk_nodes(gltf):
    """Yield (node index, world matrix) for every node of the default scene."""
    scene = gltf["scenes"][gltf.get("scene", 0)]
    stack = [(n, np.eye(4)) for n in reversed(scene["nodes"])]
    while stack:
        idx, parent = stack.pop()
        node = gltf["nodes"][idx]
        world = parent @ node_local_matrix(node)
        yield idx, world
        for c in reversed(node.get("children", [])):
            stack.append((c, world))


def write_ply(path, positions, faces, normals):
    n = len(positions)
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {n}",
              "property float x", "property float y", "property float z"]
    if normals is not None:
        header += ["property float nx", "property float ny", "property float nz"]
    header += [f"element face {len(faces)}", "property list uchar uint vertex_indices",
               "end_header"]
    vert = positions.astype("<f4")
    if normals is not None:
        vert = np.concatenate([vert, normals.astype("<f4")], axis=1)
    face_rec = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<u4", (3,))])
    face_rec["n"] = 3
    face_rec["i"] = faces
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(np.ascontiguousarray(vert).tobytes())
        f.write(face_rec.tobytes())


class Unsupported(NotImplementedError):
    """Something of the scene that this script cannot render as pathwave does."""


# Material extensions whose parameters `mitsuba_bsdf` reads; any other is refused.
KNOWN_MATERIAL_EXTENSIONS = {"KHR_materials_emissive_strength", "KHR_materials_transmission",
                             "KHR_materials_ior", "KHR_materials_volume"}


def mitsuba_bsdf(mat, label):
    """The Mitsuba BSDF of glTF material `mat` (a dict; `label` names it in errors) as pathwave
    shades it, and its kind ('diffuse', 'glass' or 'mirror'); raises Unsupported for anything
    this mapping does not reproduce exactly."""
    def refuse(why):
        raise Unsupported(f"{label}: {why}; mitsuba_reference.py converts only Lambertian "
                          "materials, smooth solid glass and white perfect mirrors")
    pbr = mat.get("pbrMetallicRoughness", {})
    ext = mat.get("extensions", {})
    unknown = sorted(set(ext) - KNOWN_MATERIAL_EXTENSIONS)
    if unknown:
        refuse(f"material extension(s) {', '.join(unknown)}")
    textures = sorted([k for k in mat if k.endswith("Texture") and k != "occlusionTexture"]
                      + [k for k in pbr if k.endswith("Texture")]
                      + [f"{e}.{k}" for e, v in ext.items() for k in v if k.endswith("Texture")])
    if textures:
        refuse(f"textures ({', '.join(textures)})")
    if mat.get("alphaMode", "OPAQUE") != "OPAQUE":
        refuse(f"alphaMode {mat['alphaMode']}")
    base = [float(c) for c in list(pbr.get("baseColorFactor", [1, 1, 1, 1]))[:3]]
    metallic = float(pbr.get("metallicFactor", 1.0))
    roughness = float(pbr.get("roughnessFactor", 1.0))
    transmission = float(ext.get("KHR_materials_transmission", {}).get("transmissionFactor", 0.0))
    emissive = max(mat.get("emissiveFactor", [0, 0, 0])) > 0
    double_sided = bool(mat.get("doubleSided", False))
    if metallic == 0 and roughness == 1 and transmission == 0:
        if double_sided:
            refuse("doubleSided on an opaque material (pathwave scatters and emits on both "
                   "sides; Mitsuba's diffuse and area emitter on the front only)")
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": base}}, "diffuse"
    if emissive:
        refuse("emission on a material that is not Lambertian")
    if metallic == 0 and roughness == 0 and transmission == 1:
        volume = ext.get("KHR_materials_volume")
        if volume is None or not float(volume.get("thicknessFactor", 0.0)) > 0:
            refuse("thin-walled glass (no KHR_materials_volume thickness)")
        distance = float(volume.get("attenuationDistance", math.inf))
        color = volume.get("attenuationColor", [1, 1, 1])
        if math.isfinite(distance) and distance > 0 and min(color) < 1:
            refuse("absorbing glass (KHR_materials_volume attenuation)")
        ior = float(ext.get("KHR_materials_ior", {}).get("ior", 1.5))
        if not (math.isfinite(ior) and ior > 0):
            refuse(f"ior {ior}")
        bsdf = {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}
        if base != [1.0, 1.0, 1.0]:
            bsdf["specular_transmittance"] = {"type": "rgb", "value": base}
        return bsdf, "glass"
    if metallic == 1 and roughness == 0:
        if base != [1.0, 1.0, 1.0]:
            refuse(f"a smooth metal of base colour {base} (pathwave's Schlick Fresnel with F0 = "
                   "base colour depends on the angle unless the base is white)")
        if double_sided:
            refuse("doubleSided on a mirror")
        return {"type": "conductor", "material": "none"}, "mirror"
    refuse(f"metallic {metallic}, roughness {roughness}, transmission {transmission}")


def gltf_to_mitsuba(path, width, height, integrator, max_depth, tmpdir, rr_depth=5):
    gltf, binary = read_gltf(path)
    buffers = load_buffers(gltf, os.path.dirname(os.path.abspath(path)), binary)
    materials = gltf.get("materials", [])

    shapes = {}
    camera = None
    any_emitter = False
    info = {"meshes": []}
    for node_idx, world in walk_nodes(gltf):
        node = gltf["nodes"][node_idx]
        if "camera" in node:
            if camera is not None:
                raise ValueError("more than one camera node")
            cam = gltf["cameras"][node["camera"]]
            if cam["type"] != "perspective":
                raise NotImplementedError("only perspective cameras")
            camera = (cam["perspective"], world)
        light = node.get("extensions", {}).get("KHR_lights_punctual")
        if light is not None:
            l = gltf["extensions"]["KHR_lights_punctual"]["lights"][light["light"]]
            rgb = [c * l.get("intensity", 1.0) for c in l.get("color", [1, 1, 1])]
            name = f"light{light['light']}"
            if l["type"] == "point":
                shapes[name] = {"type": "point", "position": world[:3, 3].tolist(),
                                "intensity": {"type": "rgb", "value": rgb}}
            elif l["type"] == "directional":
                d = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
                shapes[name] = {"type": "directional", "direction": (d / np.linalg.norm(d)).tolist(),
                                "irradiance": {"type": "rgb", "value": rgb}}
            else:
                raise NotImplementedError(f"{l['type']} lights (Mitsuba's spot has another falloff)")
            any_emitter = True
            info.setdefault("lights", []).append({"type": l["type"], "rgb": rgb})
        if "mesh" not in node:
            continue
        mesh = gltf["meshes"][node["mesh"]]
        lin = world[:3, :3]
        det = np.linalg.det(lin)
        normal_m = np.linalg.inv(lin).T
        for pi, prim in enumerate(mesh["primitives"]):
            if prim.get("mode", 4) != 4:
                raise NotImplementedError("only triangle lists (mode 4)")
            pos = read_accessor(gltf, buffers, prim["attributes"]["POSITION"]).astype(np.float64)
            pos_w = pos @ lin.T + world[:3, 3]
            if "indices" in prim:
                idx = read_accessor(gltf, buffers, prim["indices"]).astype(np.uint32)
            else:
                idx = np.arange(len(pos), dtype=np.uint32)
            faces = idx.reshape(-1, 3)
            if det < 0:  # glTF: negative determinant => clockwise is front; keep the front
                faces = faces[:, [0, 2, 1]]
            nrm_w = None
            if "NORMAL" in prim["attributes"]:
                nrm = read_accessor(gltf, buffers, prim["attributes"]["NORMAL"]).astype(np.float64)
                nrm_w = nrm @ normal_m.T
                nrm_w /= np.linalg.norm(nrm_w, axis=1, keepdims=True)
            if "material" not in prim:
                raise Unsupported(f"mesh {node['mesh']} primitive {pi}: no material (glTF's "
                                  "default material is a rough metal, which this script does "
                                  "not convert)")
            mat = materials[prim["material"]]
            bsdf, kind = mitsuba_bsdf(mat, f"material {prim['material']} "
                                           f"'{mat.get('name', '')}'")
            base = list(mat.get("pbrMetallicRoughness", {}).get("baseColorFactor", [1, 1, 1, 1]))[:3]
            strength = mat.get("extensions", {}).get("KHR_materials_emissive_strength", {}) \
                .get("emissiveStrength", 1.0)
            emission = [e * strength for e in mat.get("emissiveFactor", [0, 0, 0])]

            name = f"n{node_idx}_{mesh.get('name', 'mesh')}_{pi}"
            ply = os.path.join(tmpdir, name + ".ply")
            write_ply(ply, pos_w, faces, nrm_w)
            shape = {
                "type": "ply",
                "filename": ply,
                "face_normals": nrm_w is None,
                "bsdf": bsdf,
            }
            if max(emission) > 0:
                any_emitter = True
                shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": emission}}
            shapes[name] = shape
            info["meshes"].append({"name": name, "triangles": int(len(faces)),
                                   "smooth_normals": nrm_w is not None, "bsdf": kind,
                                   "albedo": base,
                                   "emission": emission})
    if camera is None:
        raise ValueError("no camera node")
    persp, cam_world = camera
    to_world = cam_world @ np.diag([-1.0, 1.0, -1.0, 1.0])
    import mitsuba as mi
    scene = {
        "type": "scene",
        "integrator": {"type": integrator, "max_depth": max_depth, "rr_depth": rr_depth},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": math.degrees(persp["yfov"]),
            "near_clip": persp.get("znear", 1e-3),
            "far_clip": persp.get("zfar", 1e4),
            "to_world": mi.ScalarTransform4f(to_world.tolist()),
            "film": {"type": "hdrfilm", "width": width, "height": height,
                     "pixel_format": "rgb", "rfilter": {"type": "box"}},
            "sampler": {"type": "independent"},
        },
    }
    scene.update(shapes)
    if not any_emitter:
        scene["environment"] = {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}}
    info["environment"] = "constant radiance 1" if not any_emitter else "none (black)"
    info["yfov_deg"] = math.degrees(persp["yfov"])
    info["camera_to_world"] = to_world.tolist()
    return scene, info


# ---------------------------------------------------------------------------------------------

def choose_llvm_library():
    """Dr.Jit's LLVM backend aborts on LLVM 15 here ("Cannot select: fminimum"): unless
    DRJIT_LIBLLVM_PATH is set, point it at the newest system libLLVM (e.g. Debian's libllvm19)."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return
    import glob
    import re
    best = None
    for path in glob.glob("/usr/lib/*/libLLVM*.so*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*"):
        m = re.search(r"libLLVM(?:-|\.so\.)(\d+)", path)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), path)
    if best is not None and best[0] >= 16:
        os.environ["DRJIT_LIBLLVM_PATH"] = best[1]


def llvm_works():
    """Try a tiny llvm_ad_rgb render in a child process (a broken LLVM aborts the process)."""
    import subprocess
    code = ("import mitsuba as mi; mi.set_variant('llvm_ad_rgb'); d = mi.cornell_box(); "
            "d['sensor']['film']['width'] = d['sensor']['film']['height'] = 8; "
            "print(mi.render(mi.load_dict(d), spp=2).numpy().mean())")
    try:
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=600)
    except subprocess.TimeoutExpired:
        return False
    return r.returncode == 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("gltf")
    ap.add_argument("--integrator", default="path", choices=["path", "ptracer"])
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--spp", type=int, default=1024, help="total samples per pixel")
    ap.add_argument("--passes", type=int, default=16, help="independent passes (seeds)")
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--height", type=int, default=64)
    ap.add_argument("--seed-base", type=int, default=0)
    ap.add_argument("--variant", default=None, help="default: llvm_ad_rgb, else scalar_rgb")
    ap.add_argument("--max-lanes", type=int, default=1 << 22,
                    help="split a pass into render calls of at most this many samples")
    ap.add_argument("--covered-stats", type=int, default=0, metavar="SPP",
                    help="also render max_depth 1 with SPP samples and report, in the JSON, the "
                         "mean and standard error of the pixels where it is 0 in every channel "
                         "(fully covered by non-emitting geometry in an environment-lit scene)")
    ap.add_argument("--out", required=True, help="output path without extension")
    args = ap.parse_args()

    choose_llvm_library()
    variant = args.variant
    if variant is None:
        variant = "llvm_ad_rgb" if llvm_works() else "scalar_rgb"
        if variant == "scalar_rgb":
            print("llvm_ad_rgb unusable here; using scalar_rgb", file=sys.stderr)
    import mitsuba as mi
    mi.set_variant(variant)

    if args.spp % args.passes:
        sys.exit("--spp must be a multiple of --passes")
    spp_pass = args.spp // args.passes
    pixels = args.width * args.height
    chunks = max(1, math.ceil(pixels * spp_pass / args.max_lanes))
    while spp_pass % chunks:
        chunks += 1
    spp_chunk = spp_pass // chunks

    with tempfile.TemporaryDirectory() as tmp:
        try:
            scene_dict, info = gltf_to_mitsuba(args.gltf, args.width, args.height,
                                               args.integrator, args.max_depth, tmp)
        except (NotImplementedError, ValueError) as e:
            sys.exit(f"{args.gltf}: {e}")
        scene = mi.load_dict(scene_dict)
        scene_d1 = None
        if args.covered_stats:
            scene_dict["integrator"]["max_depth"] = 1
            scene_d1 = mi.load_dict(scene_dict)
    t0 = time.perf_counter()
    passes = []
    for p in range(args.passes):
        acc = np.zeros((args.height, args.width, 3))
        for c in range(chunks):
            seed = args.seed_base + p * chunks + c
            img = np.array(mi.render(scene, spp=spp_chunk, seed=seed), dtype=np.float64)
            acc += img[:, :, :3]
        passes.append(acc / chunks)
        print(f"pass {p + 1}/{args.passes}: mean {passes[-1].reshape(-1, 3).mean(0)} "
              f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    wall = time.perf_counter() - t0
    stack = np.stack(passes)
    mean = stack.mean(0)
    var = stack.var(0, ddof=1) / args.passes if args.passes > 1 else np.zeros_like(mean)

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    mi.Bitmap(mean.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(args.out + ".exr")
    mi.Bitmap(var.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(args.out + "_var.exr")
    mean_rgb = mean.reshape(-1, 3).mean(0)
    meta = {
        "scene": os.path.splitext(os.path.basename(args.gltf))[0],
        "gltf": args.gltf,
        "integrator": args.integrator,
        "max_depth": args.max_depth,
        "rr_depth": 5,
        "spp": args.spp,
        "passes": args.passes,
        "spp_per_pass": spp_pass,
        "render_calls_per_pass": chunks,
        "seed_base": args.seed_base,
        "variant": variant,
        "llvm_library": os.environ.get("DRJIT_LIBLLVM_PATH") if variant.startswith("llvm") else None,
        "mitsuba": mi.__version__,
        "rfilter": "box",
        "resolution": [args.width, args.height],
        "environment": info["environment"],
        "wall_s": wall,
        "mean_rgb": mean_rgb.tolist(),
        "mean": float(mean_rgb.mean()),
        "mean_rgb_stderr": (stack.reshape(args.passes, -1, 3).mean(1).std(0, ddof=1)
                            / math.sqrt(args.passes)).tolist() if args.passes > 1 else None,
        "noise_floor_relmse": float(np.mean(var / (mean * mean + 1e-2))),
        "noise_floor_relmse_def": "mean over pixels and channels of var / (mean^2 + 0.01)",
        "pass_means_rgb": stack.reshape(args.passes, -1, 3).mean(1).tolist(),
        "meshes": info["meshes"],
        "command": " ".join(shlex.quote(a) for a in ["python3"] + sys.argv),
    }
    if scene_d1 is not None:
        d1 = np.zeros((args.height, args.width, 3))
        n1 = max(1, math.ceil(pixels * args.covered_stats / args.max_lanes))
        for c in range(n1):
            d1 += np.array(mi.render(scene_d1, spp=args.covered_stats // n1,
                                     seed=10**6 + c), dtype=np.float64)[:, :, :3]
        covered = (d1 == 0).all(axis=2)
        pm = stack[:, covered, :].mean(axis=1)  # (passes, 3): per-pass covered-pixel means
        cm = pm.mean(0)
        cse = pm.std(0, ddof=1) / math.sqrt(args.passes)
        meta["covered_pixels"] = {
            "definition": f"pixels whose max_depth 1 render ({args.covered_stats} spp) is 0 in "
                          "every channel",
            "count": int(covered.sum()),
            "mean_rgb": cm.tolist(),
            "stderr_rgb": cse.tolist(),
            "mean": float(cm.mean()),
            "stderr": float(pm.mean(1).std(ddof=1) / math.sqrt(args.passes)),
        }
        print(json.dumps(meta["covered_pixels"]))
    with open(args.out + ".json", "w") as f:
        json.dump(meta, f, indent=1)
    print(json.dumps({k: meta[k] for k in ("mean_rgb", "mean_rgb_stderr", "wall_s",
                                           "noise_floor_relmse")}))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes the sphere test scenes into tests/data/scenes/ (standard library only).

- `white_sphere.gltf`: a flat-shaded convex white sphere (albedo 1, no NORMAL, so the loader
  gives each triangle its own normal) and no emitter, so it is lit by the uniform white
  environment of radiance 1. A convex surface does not see itself: from max depth 2 on every
  pixel reads exactly 1, with every estimator.
- `smooth_area.gltf` and `smooth_env.gltf`: a diffuse sphere and curved walls with interpolated
  vertex normals (shading normal != geometric normal), lit by a small area light in the first
  and by the white environment in the second. Path, light and bdpt treat shading normals
  differently (light paths need the adjoint correction), so they disagree where that is wrong.
- `grey_sphere.gltf`, `mirror_sphere.gltf`, `glass_sphere.gltf`: the same sphere of albedo 0.5,
  of a white perfect mirror and of smooth glass (solid, ior 1.5): under the environment they
  read 0.5, 1 and 1 (the mirror and the glass with unbounded depth).
- `smooth_white_sphere.gltf`: the white sphere with interpolated normals, coarse (8 x 16).
- `furnace_glass_mirror.gltf`: a closed box of walls that emit radiance 1 and reflect half the
  light (Lambertian), holding a smooth glass sphere and a white perfect mirror sphere. Both are
  lossless, so with unbounded depth every pixel that path tracing or bdpt sees reads 2; a light
  tracer reads 2 on the walls and 0 where the camera sees a sphere directly.
- `alpha_screen.gltf`: a screen that fills the view in front of a black wall emitting radiance
  1. Its left half is cut out (alphaMode MASK) by a checker in the alpha of an RGBA texture read
  through TEXCOORD_1 and a KHR_texture_transform; its right half is blended (BLEND) with alpha
  0.6 (factor) x 0.5 (COLOR_0). Both are black, so every estimator must read exactly 1 through
  the holes, 0 on the checker's opaque cells and 0.7 on the blended half.
- `volume_slab.gltf`: a slab (0.5 thick) of index-matched glass (ior 1: no refraction, no
  reflection) with KHR_materials_volume attenuation colour (0.5, 0.25, 0.8) at distance 0.5, in
  front of a black wall emitting 1, seen head-on through a narrow field of view: path tracing
  and bdpt read the attenuation colour (Beer-Lambert over the slab's thickness).
- `absorbing_glass.gltf`: two rough glass spheres (roughness 0.3 and 0.25), both absorbing
  (coloured attenuation), in a room under an area light: bdpt connects points inside them, so
  path = light = bdpt checks the absorption of connections as well as of traced segments (rough,
  so that a light tracer sees them too).
- `materials.gltf`: the glTF metallic-roughness model's non-delta lobes in a room with an area
  light: a rough gold metal sphere, a rough and a medium-rough dielectric ("plastic") sphere,
  a half-metallic one, a rough glass sphere, and a far wall with a normal texture of round
  bumps. Every estimator sees every lobe, so path = light = bdpt.
- `caustic_mirror.gltf` and `bulb_in_shade.gltf` (`caustics()`, also copied into scenes/): a
  glass sphere's caustic seen in a mirror, and a bulb inside a closed smooth glass shade; for
  vertex merging, with Mitsuba references in tests/data/reference/.

OUT_DIR, when set, is the folder to write to instead.
"""
import base64
import json
import math
import os
import shutil
import struct
import zlib


def uv_sphere(center, radius, rings, segments, inward=False):
    """Positions, smooth normals and CCW (outward, or inward) triangle indices of a UV sphere."""
    pos, nor, idx = [], [], []
    for i in range(rings + 1):
        theta = math.pi * i / rings
        for j in range(segments + 1):
            phi = 2 * math.pi * j / segments
            n = [math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)]
            pos.append([center[k] + radius * n[k] for k in range(3)])
            nor.append([-x for x in n] if inward else n)
    for i in range(rings):
        for j in range(segments):
            a = i * (segments + 1) + j
            b = a + segments + 1
            tris = []
            if i != 0:
                tris.append((a, a + 1, b))
            if i != rings - 1:
                tris.append((a + 1, b + 1, b))
            for t in tris:
                idx += [t[0], t[2], t[1]] if inward else list(t)
    return pos, nor, idx


def flat(pos, idx):
    """Unindexed copy: every triangle its own three vertices (the loader then shades it flat)."""
    return [pos[i] for i in idx], list(range(len(idx)))


def curved_wall(y0, y1, radius, angle0, angle1, segments):
    """A vertical section of a cylinder about the y axis, seen from inside (normals inward)."""
    pos, nor, idx = [], [], []
    for j in range(segments + 1):
        phi = angle0 + (angle1 - angle0) * j / segments
        c, s = math.cos(phi), math.sin(phi)
        for y in (y0, y1):
            pos.append([radius * c, y, radius * s])
            nor.append([-c, 0.0, -s])
    for j in range(segments):
        a, b = 2 * j, 2 * j + 2
        # Fronts face the axis: (a, b, a+1) winds counter-clockwise seen from inside.
        idx += [a, b, a + 1, b, b + 1, a + 1]
    return pos, nor, idx


def quad(p, u, v):
    a = p
    b = [p[i] + u[i] for i in range(3)]
    c = [p[i] + u[i] + v[i] for i in range(3)]
    d = [p[i] + v[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    length = sum(x * x for x in n) ** 0.5
    return [a, b, c, d], [[x / length for x in n]] * 4, [0, 1, 2, 0, 2, 3]


def png_rgb(width, height, pixel, alpha=False):
    """A PNG (8-bit RGB, or RGBA with `alpha`) of pixel(x, y) -> (r, g, b[, a]) in [0, 255], as
    bytes."""
    rows = b"".join(b"\x00" + bytes(c for x in range(width) for c in pixel(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    header = struct.pack(">IIBBBBB", width, height, 8, 6 if alpha else 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def bump_normal_map(size, cells):
    """A tangent-space normal map of round bumps, cells x cells of them, encoded as glTF wants
    ((n + 1) / 2, +y up in texture space)."""
    def pixel(x, y):
        u = (x + 0.5) / size * cells % 1.0 - 0.5
        v = (y + 0.5) / size * cells % 1.0 - 0.5
        r = math.hypot(u, v)
        if r >= 0.4:
            n = (0.0, 0.0, 1.0)
        else:
            # A spherical cap: the normal tilts outwards with the radius; texture v runs down.
            s = r / 0.4 * 0.8
            n = (u / max(r, 1e-9) * s, -v / max(r, 1e-9) * s, math.sqrt(1 - s * s))
        return tuple(round((c + 1) * 0.5 * 255) for c in n)
    return png_rgb(size, size, pixel)


def write(name, meshes_in, materials, camera, extensions=(), images=(), lights=()):
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []

    def add(data, fmt, count, kind, target, minmax=None):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        acc = {"bufferView": len(views) - 1, "componentType": fmt, "count": count, "type": kind}
        if minmax:
            acc["min"], acc["max"] = minmax
        accessors.append(acc)
        return len(accessors) - 1

    for mesh_name, material, (positions, normals, indices, *rest) in meshes_in:
        fl = [x for p in positions for x in p]
        lo = [min(p[i] for p in positions) for i in range(3)]
        hi = [max(p[i] for p in positions) for i in range(3)]
        attrs = {"POSITION": add(struct.pack(f"<{len(fl)}f", *fl), 5126, len(positions), "VEC3", 34962, (lo, hi))}
        if normals is not None:
            nf = [x for n in normals for x in n]
            attrs["NORMAL"] = add(struct.pack(f"<{len(nf)}f", *nf), 5126, len(normals), "VEC3", 34962)
        # Optional: TEXCOORD_0, TEXCOORD_1, COLOR_0 (RGBA).
        for (attr, kind), values in zip([("TEXCOORD_0", "VEC2"), ("TEXCOORD_1", "VEC2"), ("COLOR_0", "VEC4")], rest):
            if values is not None:
                vf = [x for v in values for x in v]
                attrs[attr] = add(struct.pack(f"<{len(vf)}f", *vf), 5126, len(values), kind, 34962)
        ind = add(struct.pack(f"<{len(indices)}I", *indices), 5125, len(indices), "SCALAR", 34963)
        meshes.append({"name": mesh_name, "primitives": [
            {"attributes": attrs, "indices": ind, "mode": 4, "material": material}]})
        nodes.append({"name": mesh_name, "mesh": len(meshes) - 1})
    nodes.append({"name": "camera", "camera": 0, "translation": camera[0], "rotation": camera[1]})
    # KHR_lights_punctual: (light, translation, rotation) each on a node of its own.
    for i, (light, translation, rotation) in enumerate(lights):
        nodes.append({"name": light["name"], "translation": translation, "rotation": rotation,
                      "extensions": {"KHR_lights_punctual": {"light": i}}})
    gltf = {
        "asset": {"version": "2.0", "generator": "scenes/make_spheres.py"},
        "scene": 0,
        "scenes": [{"name": name, "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [{"type": "perspective", "name": "camera",
                     "perspective": {"yfov": camera[2], "aspectRatio": 1.0, "znear": 0.001, "zfar": 100.0}}],
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    }
    if lights:
        gltf["extensions"] = {"KHR_lights_punctual": {"lights": [l for l, _, _ in lights]}}
        extensions = list(extensions) + ["KHR_lights_punctual"]
    if extensions:
        gltf["extensionsUsed"] = list(extensions)
    if images:
        gltf["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()} for png in images]
        gltf["textures"] = [{"source": i} for i in range(len(images))]
    out = os.path.join(os.environ.get("OUT_DIR") or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "scenes"), name + ".gltf")
    with open(out, "w") as f:
        json.dump(gltf, f, indent=1)
        f.write("\n")


def material(name, rgb, emission=None, metallic=0, roughness=None):
    pbr = {"baseColorFactor": list(rgb) + [1], "metallicFactor": metallic}
    if roughness is not None:
        pbr["roughnessFactor"] = roughness
    m = {"name": name, "pbrMetallicRoughness": pbr}
    if emission:
        m["emissiveFactor"] = [1, 1, 1]
        m["extensions"] = {"KHR_materials_emissive_strength": {"emissiveStrength": emission}}
    return m


def glass(name, ior=1.5, roughness=0, attenuation=None):
    """Glass bounding a solid body (as ../shared/reference/glass_mirror.gltf); `attenuation`:
    (attenuationColor, attenuationDistance)."""
    volume = {"thicknessFactor": 1.0}
    if attenuation:
        volume["attenuationColor"], volume["attenuationDistance"] = attenuation
    return {"name": name, "doubleSided": True,
            "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0,
                                     "roughnessFactor": roughness},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                           "KHR_materials_ior": {"ior": ior},
                           "KHR_materials_volume": volume}}


def outward_box(lo, hi):
    """The six faces of the box [lo, hi], fronts facing out (the boundary of a solid)."""
    pos, nor, idx = [], [], []
    centre = [(lo[i] + hi[i]) / 2 for i in range(3)]
    e = [hi[i] - lo[i] for i in range(3)]
    for axis in range(3):
        u, v = [0, 0, 0], [0, 0, 0]
        u[(axis + 1) % 3], v[(axis + 2) % 3] = e[(axis + 1) % 3], e[(axis + 2) % 3]
        for side in (lo, hi):
            p = list(lo)
            p[axis] = side[axis]
            q = quad(p, u, v)
            face_centre = [p[i] + 0.5 * (u[i] + v[i]) for i in range(3)]
            out = [face_centre[i] - centre[i] for i in range(3)]
            if sum(q[1][0][i] * out[i] for i in range(3)) < 0:
                q = quad(p, v, u)
            idx += [len(pos) + k for k in q[2]]
            pos += q[0]
            nor += q[1]
    return pos, nor, idx


def box(half):
    """The six faces of a cube about the origin, fronts facing in: floor, ceiling, x = -h,
    x = +h, z = -h, z = +h."""
    h = half
    faces = [([-h, -h, -h], [2 * h, 0, 0], [0, 0, 2 * h]), ([-h, h, -h], [2 * h, 0, 0], [0, 0, 2 * h]),
             ([-h, -h, -h], [0, 2 * h, 0], [0, 0, 2 * h]), ([h, -h, -h], [0, 2 * h, 0], [0, 0, 2 * h]),
             ([-h, -h, -h], [2 * h, 0, 0], [0, 2 * h, 0]), ([-h, -h, h], [2 * h, 0, 0], [0, 2 * h, 0])]
    pos, nor, idx = [], [], []
    for p, u, v in faces:
        q = quad(p, u, v)
        centre = [p[i] + 0.5 * (u[i] + v[i]) for i in range(3)]
        if sum(q[1][0][i] * centre[i] for i in range(3)) > 0:  # facing out: swap the winding
            q = quad(p, v, u)
        idx += [len(pos) + k for k in q[2]]
        pos += q[0]
        nor += q[1]
    return pos, nor, idx


IDENTITY = [0, 0, 0, 1]


def main():
    # The white sphere fills most of the frame; flat shaded (no NORMAL).
    pos, _, idx = uv_sphere([0, 0, 0], 1.0, 16, 32)
    fpos, fidx = flat(pos, idx)
    write("white_sphere", [("sphere", 0, (fpos, None, fidx))], [material("white", [1, 1, 1])],
          ([0, 0, 3.2], IDENTITY, 0.75))

    # The white furnace's other spheres, flat shaded like it: albedo 0.5 reads 0.5, a white
    # perfect mirror and smooth glass (a convex, lossless polyhedron) read 1 with unbounded depth.
    write("grey_sphere", [("sphere", 0, (fpos, None, fidx))], [material("grey", [0.5, 0.5, 0.5])],
          ([0, 0, 3.2], IDENTITY, 0.75))
    write("mirror_sphere", [("sphere", 0, (fpos, None, fidx))],
          [material("mirror", [1, 1, 1], metallic=1, roughness=0)], ([0, 0, 3.2], IDENTITY, 0.75))
    write("glass_sphere", [("sphere", 0, (fpos, None, fidx))], [glass("glass")],
          ([0, 0, 3.2], IDENTITY, 0.75),
          ["KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume"])

    # The same lighting on a coarse sphere with interpolated normals: the shading-normal
    # Lambertian loses the light between the shading and the geometric horizons (about 0.6%
    # here), and every estimator must lose the same amount.
    pos, nor, idx = uv_sphere([0, 0, 0], 1.0, 8, 16)
    write("smooth_white_sphere", [("sphere", 0, (pos, nor, idx))], [material("white", [1, 1, 1])],
          ([0, 0, 3.2], IDENTITY, 0.75))

    # The smooth-normal room: an open-fronted half-cylinder of walls about a floor, a diffuse
    # sphere with interpolated normals, coloured so that a channel mix-up shows.
    sphere = uv_sphere([-0.3, -0.5, -0.1], 0.5, 12, 24)
    # The wall wraps further round on the left than on the right: nothing is mirror-symmetric.
    # It starts at the side (angle pi), so the camera never sees its back.
    wall = curved_wall(-1.0, 1.0, 1.2, math.pi, 1.9 * math.pi, 12)
    floor = quad([-1.2, -1.0, 1.2], [2.4, 0, 0], [0, 0, -2.4])
    mats = [material("sphere", [0.8, 0.55, 0.3]), material("wall", [0.3, 0.6, 0.75]),
            material("floor", [0.7, 0.7, 0.7])]
    geo = [("sphere", 0, sphere), ("wall", 1, wall), ("floor", 2, floor)]
    camera = ([0, 0.1, 3.4], IDENTITY, 0.8)
    write("smooth_env", geo, mats, camera)
    lamp = quad([0.05, 0.98, -0.6], [0.5, 0, 0], [0, 0, 0.5])
    write("smooth_area", geo + [("lamp", 3, lamp)], mats + [material("lamp", [0, 0, 0], 12.0)],
          camera, ["KHR_materials_emissive_strength"])

    # The glass and mirror furnace: the camera inside the box, both spheres in view.
    furnace = [("walls", 0, box(2.0)),
               ("glass", 1, uv_sphere([-0.75, -0.2, -0.6], 0.6, 32, 64)),
               ("mirror", 2, uv_sphere([0.75, 0.1, -0.9], 0.6, 32, 64))]
    write("furnace_glass_mirror", furnace,
          [material("walls", [0.5, 0.5, 0.5], 1.0), glass("glass"),
           material("mirror", [1, 1, 1], metallic=1, roughness=0)],
          ([0, 0, 1.8], IDENTITY, 0.9),
          ["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior",
           "KHR_materials_volume"])

    # Rough lobes under an area light, in a box open to the camera's side.
    room = box(1.0)
    # Floor, ceiling and the side walls; the far wall (z = -1) apart, with texture coordinates
    # for its normal texture: open towards the camera.
    room = (room[0][:16], room[1][:16], room[2][:24])
    wall = quad([-1.0, -1.0, -1.0], [2.0, 0, 0], [0, 2.0, 0])
    wall = wall + ([[0, 1], [1, 1], [1, 0], [0, 0]],)
    balls = [("gold", 1, uv_sphere([-0.45, -0.62, -0.3], 0.38, 24, 48)),
             ("plastic", 2, uv_sphere([0.42, -0.66, -0.35], 0.34, 24, 48)),
             ("satin", 3, uv_sphere([-0.05, -0.75, 0.35], 0.25, 16, 32)),
             ("alloy", 4, uv_sphere([0.55, -0.2, -0.65], 0.2, 16, 32))]
    lamp = quad([-0.25, 0.98, -0.25], [0.5, 0, 0], [0, 0, 0.5])
    assert lamp[1][0][1] < 0  # the lamp faces down
    bumpy = material("bumpy wall", [0.6, 0.62, 0.7], roughness=0.5)
    bumpy["normalTexture"] = {"index": 0, "scale": 1.0}
    write("materials", [("room", 0, room)] + balls + [("lamp", 5, lamp),
                                                      ("frosted", 6, uv_sphere([0.05, -0.1, -0.5], 0.3, 24, 48)),
                                                      ("wall", 7, wall)],
          [material("room", [0.7, 0.66, 0.6]),
           material("gold", [1.0, 0.78, 0.34], metallic=1, roughness=0.35),
           material("plastic", [0.15, 0.35, 0.8], roughness=0.3),
           material("satin", [0.8, 0.2, 0.15], roughness=0.6),
           material("alloy", [0.9, 0.9, 0.9], metallic=0.5, roughness=0.2),
           material("lamp", [0, 0, 0], 8.0),
           glass("frosted", roughness=0.3),
           bumpy],
          ([0, 0, 3.0], IDENTITY, 0.75),
          ["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior",
           "KHR_materials_volume"], [bump_normal_map(128, 4)])


def alpha_screen():
    # The camera at z = 2 sees exactly x, y in [-1, 1] at z = 0 (yfov = 2 atan(1/2)), where the
    # screen is; the emitting wall behind it fills the view.
    left = quad([-1, -1, 0], [1, 0, 0], [0, 2, 0])
    right = quad([0, -1, 0], [1, 0, 0], [0, 2, 0])
    # quad's corners: (x0, y0), (x1, y0), (x1, y1), (x0, y1); texture v runs down the image.
    uv1 = [[0, 1], [1, 1], [1, 0], [0, 0]]
    unused_uv0 = [[0.9, 0.9]] * 4
    wall = quad([-2, -2, -0.5], [4, 0, 0], [0, 4, 0])
    # A 4 x 4 checker in alpha: opaque where x + y is even. Read through scale (1, 2) and offset
    # (0.25, 0), it covers the 32 x 64 pixels of the left half with 8 x 8-pixel cells at 64 x 64.
    checker = png_rgb(4, 4, lambda x, y: (0, 0, 0, 255 if (x + y) % 2 == 0 else 0), alpha=True)
    mask = {"name": "mask", "alphaMode": "MASK", "alphaCutoff": 0.5,
            "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0,
                                     "baseColorTexture": {"index": 0, "texCoord": 0, "extensions": {
                                         "KHR_texture_transform": {"offset": [0.25, 0], "scale": [1, 2],
                                                                   "texCoord": 1}}}}}
    blend = {"name": "blend", "alphaMode": "BLEND",
             "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 0.6], "metallicFactor": 0}}
    write("alpha_screen",
          [("mask", 0, (left[0], left[1], left[2], unused_uv0, uv1)),
           ("blend", 1, (right[0], right[1], right[2], None, None, [[1, 1, 1, 0.5]] * 4)),
           ("wall", 2, wall)],
          [mask, blend, material("wall", [0, 0, 0], 1.0)],
          ([0, 0, 2], IDENTITY, 2 * math.atan(0.5)),
          ["KHR_materials_emissive_strength", "KHR_texture_transform"], [checker])


def volumes():
    volume_ext = ["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior",
                  "KHR_materials_volume"]
    slab = outward_box([-1, -1, -0.25], [1, 1, 0.25])
    wall = quad([-2, -2, -1], [4, 0, 0], [0, 4, 0])
    write("volume_slab", [("slab", 0, slab), ("wall", 1, wall)],
          [glass("slab", ior=1.0, attenuation=([0.5, 0.25, 0.8], 0.5)), material("wall", [0, 0, 0], 1.0)],
          ([0, 0, 3], IDENTITY, 0.1), volume_ext)

    room = box(1.0)
    lamp = quad([-0.25, 0.98, -0.25], [0.5, 0, 0], [0, 0, 0.5])
    room = (room[0][:20], room[1][:20], room[2][:30])  # open towards the camera
    write("absorbing_glass",
          [("room", 0, room), ("lamp", 1, lamp),
           ("rough", 2, uv_sphere([-0.4, -0.55, -0.2], 0.42, 24, 48)),
           ("smoother", 3, uv_sphere([0.45, -0.6, 0.1], 0.38, 24, 48))],
          [material("room", [0.7, 0.66, 0.6]), material("lamp", [0, 0, 0], 8.0),
           glass("rough", roughness=0.3, attenuation=([0.9, 0.5, 0.3], 0.4)),
           glass("smoother", roughness=0.25, attenuation=([0.3, 0.6, 0.9], 0.5))],
          ([0, 0, 3.0], IDENTITY, 0.75), volume_ext)


def aim(d):
    """The rotation quaternion [x, y, z, w] that turns the node's -Z onto direction d."""
    n = math.sqrt(sum(x * x for x in d))
    d = [x / n for x in d]
    axis = [d[1], -d[0], 0.0]  # cross(-Z, d)
    s = math.sqrt(sum(x * x for x in axis))
    c = -d[2]  # dot(-Z, d)
    if s < 1e-9:
        return IDENTITY if c > 0 else [1, 0, 0, 0]
    half = math.atan2(s, c) / 2
    return [axis[0] / s * math.sin(half), axis[1] / s * math.sin(half), 0.0, math.cos(half)]


def punctual():
    """`punctual.gltf`: a point, a spot and a directional light next to an area light, in a room
    open at the top (where the directional light comes in) and towards the camera;
    `punctual_mirror.gltf`, the same with a mirror sphere; and
    `punctual_mitsuba.gltf`, the same without the spot (Mitsuba's spot has another falloff) and
    all diffuse, for the references tests/data/reference/punctual_mitsuba_*_d8.exr."""
    floor = quad([-1.5, -1.0, 1.5], [3.0, 0, 0], [0, 0, -3.0])
    back = quad([-1.5, -1.0, -1.5], [3.0, 0, 0], [0, 2.5, 0])
    left = quad([-1.5, -1.0, 1.5], [0, 0, -3.0], [0, 2.5, 0])
    lamp = quad([-1.2, 0.9, -1.2], [0.5, 0, 0], [0, 0, 0.5])
    assert floor[1][0][1] > 0 and back[1][0][2] > 0 and left[1][0][0] > 0 and lamp[1][0][1] < 0
    geo = [("floor", 0, floor), ("back", 1, back), ("left", 2, left), ("lamp", 3, lamp),
           ("ball", 4, uv_sphere([-0.4, -0.55, -0.3], 0.45, 24, 48)),
           ("glossy", 5, uv_sphere([0.55, -0.65, 0.1], 0.35, 24, 48))]
    mats = [material("floor", [0.7, 0.7, 0.7]), material("back", [0.6, 0.65, 0.75]),
            material("left", [0.75, 0.4, 0.35]), material("lamp", [0, 0, 0], 6.0),
            material("ball", [0.8, 0.6, 0.3]), material("glossy", [0.15, 0.35, 0.8], roughness=0.3)]
    point = ({"name": "point", "type": "point", "color": [1, 0.85, 0.6], "intensity": 1.5},
             [0.8, 0.6, -0.8], IDENTITY)
    sun_dir = [0.4, -1.0, -0.3]
    sun = ({"name": "sun", "type": "directional", "color": [1, 0.95, 0.85], "intensity": 1.2},
           [0, 5, 0], aim(sun_dir))
    spot_pos = [-0.2, 1.2, 1.0]
    spot = ({"name": "spot", "type": "spot", "color": [0.6, 0.8, 1], "intensity": 6,
             "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.45}},
            spot_pos, aim([0.4 - spot_pos[0], -1.0 - spot_pos[1], -0.2 - spot_pos[2]]))
    camera = ([0, 0.2, 3.6], IDENTITY, 0.8)
    ext = ["KHR_materials_emissive_strength"]
    write("punctual", geo, mats, camera, ext, lights=[point, spot, sun])
    # With a mirror sphere just outside the view (a light tracer cannot see a mirror, so one in
    # view would read black there), whose reflections of the delta lights onto the floor no path
    # tracer can find (light tracing and bdpt do), and where light subpaths from a delta light
    # meet a delta surface first (bdpt's weights must still leave out s = 0).
    mirror = [("mirror", 6, uv_sphere([2.1, -0.55, 0.2], 0.45, 24, 48))]
    write("punctual_mirror", geo + mirror,
          mats + [material("mirror", [1, 1, 1], metallic=1, roughness=0)],
          camera, ext, lights=[point, spot, sun])
    # Mitsuba's reference renders diffuse surfaces (the script converts no other material).
    matte = mats[:5] + [material("matte", [0.15, 0.35, 0.8])]
    write("punctual_mitsuba", geo, matte, camera, ext, lights=[point, sun])


def merge(*meshes):
    """One mesh of several (positions, normals, indices)."""
    pos, nor, idx = [], [], []
    for p, n, i in meshes:
        idx += [len(pos) + k for k in i]
        pos += p
        nor += n
    return pos, nor, idx


def room_faces(h):
    """The inward-facing walls of the cube [-h, h]^3 by name (fronts towards the centre)."""
    faces = {"floor": quad([-h, -h, h], [2 * h, 0, 0], [0, 0, -2 * h]),
             "ceiling": quad([-h, h, -h], [2 * h, 0, 0], [0, 0, 2 * h]),
             "back": quad([-h, -h, -h], [2 * h, 0, 0], [0, 2 * h, 0]),
             "front": quad([h, -h, h], [-2 * h, 0, 0], [0, 2 * h, 0]),
             "left": quad([-h, -h, h], [0, 0, -2 * h], [0, 2 * h, 0]),
             "right": quad([h, -h, -h], [0, 0, 2 * h], [0, 2 * h, 0])}
    for name, (p, n, _) in faces.items():
        centre = [sum(c[i] for c in p) / 4 for i in range(3)]
        assert sum(n[0][i] * centre[i] for i in range(3)) < 0, name  # facing in
    return faces


def tilted_quad(centre, half_w, half_h, tilt):
    """A quad of half sizes half_w (along x) and half_h about `centre`, upright and facing +z,
    then its top leant towards +z by `tilt` radians (it faces +z and down)."""
    c, s = math.cos(tilt), math.sin(tilt)
    up = [0.0, 2 * half_h * c, 2 * half_h * s]
    p = [centre[0] - half_w, centre[1] - half_h * c, centre[2] - half_h * s]
    return quad(p, [2 * half_w, 0, 0], up)


def caustics():
    """`caustic_mirror.gltf` and `bulb_in_shade.gltf` (vertex merging, issue 39), written into
    tests/data/scenes/ and copied into scenes/ (not with OUT_DIR). Specular surfaces are
    lossless (a white perfect mirror, clear smooth glass), the rest Lambertian, so that
    tests/data/reference/mitsuba_reference.py converts them exactly.

    - `caustic_mirror`: a room open towards the camera, a smooth glass sphere (solid, ior 1.5)
      on the floor under a small ceiling light in front of it, and a mirror leaning on the back
      wall. The sphere focuses the light into a caustic on the floor behind it, which the camera
      sees in the mirror: paths L S D S E, which path tracing finds only by hitting the small
      light through the sphere and bdpt not at all (no connection ends on a delta surface);
      merging does.
    - `bulb_in_shade`: a closed room lit by a small bulb (a flat-shaded emitting sphere) inside
      a closed shade of smooth glass (a shell: an outer sphere and an inner one facing inwards,
      ior 1.5 between them). All its light reaches the room through two smooth interfaces,
      which no shadow ray or connection passes."""
    ext = ["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior",
           "KHR_materials_volume"]
    walls = room_faces(1.0)
    lamp = quad([-0.12, 0.99, 0.62], [0.24, 0, 0], [0, 0, 0.24])
    assert lamp[1][0][1] < 0  # facing down
    mirror = tilted_quad([0.0, 0.42, -1.0 + 0.45 * math.sin(0.5) + 0.01], 0.8, 0.45, 0.5)
    geo = [("room", 0, merge(walls["floor"], walls["ceiling"], walls["back"])),
           ("left", 1, walls["left"]), ("right", 2, walls["right"]), ("lamp", 3, lamp),
           ("mirror", 4, mirror), ("stand", 0, outward_box([-0.07, -1.0, -0.07], [0.07, -0.8, 0.07])),
           ("glass", 5, uv_sphere([0.0, -0.47, 0.0], 0.33, 12, 24))]
    mats = [material("room", [0.75, 0.74, 0.72]), material("left", [0.7, 0.3, 0.25]),
            material("right", [0.25, 0.45, 0.7]), material("lamp", [0, 0, 0], 40.0),
            material("mirror", [1, 1, 1], metallic=1, roughness=0), glass("glass")]
    write("caustic_mirror", geo, mats, ([0, 0.55, 3.2], aim([0, -0.9, -3.2]), 0.72), ext)

    room = room_faces(1.0)
    shade_c = bulb_c = [-0.15, 0.25, -0.3]
    bulb, _, bidx = uv_sphere(bulb_c, 0.16, 6, 12)
    bpos, bidx = flat(bulb, bidx)
    geo = [("room", 0, merge(room["floor"], room["ceiling"], room["back"], room["front"])),
           ("left", 1, room["left"]), ("right", 2, room["right"]),
           ("block", 0, outward_box([0.25, -1.0, -0.55], [0.65, -0.45, -0.15])),
           ("bulb", 3, (bpos, None, bidx)),
           ("shade", 4, uv_sphere(shade_c, 0.32, 10, 20)),
           ("shade inside", 4, uv_sphere(shade_c, 0.29, 10, 20, inward=True))]
    mats = [material("room", [0.75, 0.74, 0.72]), material("left", [0.7, 0.3, 0.25]),
            material("right", [0.25, 0.45, 0.7]), material("bulb", [0, 0, 0], 6.0),
            glass("shade")]
    write("bulb_in_shade", geo, mats, ([0, -0.1, 0.95], IDENTITY, 1.2), ext)
    if not os.environ.get("OUT_DIR"):
        here = os.path.dirname(os.path.abspath(__file__))
        for name in ("caustic_mirror", "bulb_in_shade"):
            shutil.copyfile(os.path.join(here, "..", "tests", "data", "scenes", name + ".gltf"),
                            os.path.join(here, name + ".gltf"))


if __name__ == "__main__":
    main()
    alpha_screen()
    volumes()
    punctual()
    caustics()

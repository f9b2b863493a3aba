#!/usr/bin/env python3
"""Writes scenes/lamp.gltf: a closed room lit by a lamp that faces the ceiling.

The lamp is a small one-sided emitter 0.2 below the ceiling, facing up; its underside is black
and blocks. Light reaches everything the camera sees only after bouncing off the bright patch
on the ceiling, so next-event estimation from the camera finds the lamp's back almost everywhere:
the scene where bidirectional path tracing should win (BENCHMARKS.md). Run it from anywhere;
it uses only the standard library.
"""
import base64
import json
import os
import struct


def quad(p, u, v):
    """Two triangles p, p+u, p+u+v and p, p+u+v, p+v, front side u × v."""
    a = p
    b = [p[i] + u[i] for i in range(3)]
    c = [p[i] + u[i] + v[i] for i in range(3)]
    d = [p[i] + v[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    length = sum(x * x for x in n) ** 0.5
    n = [x / length for x in n]
    return [a, b, c, d], [n] * 4, [0, 1, 2, 0, 2, 3]


def cube(lo, hi):
    """Six quads with outward fronts."""
    w, h, d = (hi[i] - lo[i] for i in range(3))
    ax, ay, az = lo
    bx, by, bz = hi
    return [
        quad([bx, ay, az], [0, h, 0], [0, 0, d]),
        quad([ax, ay, az], [0, 0, d], [0, h, 0]),
        quad([ax, by, az], [0, 0, d], [w, 0, 0]),
        quad([ax, ay, az], [w, 0, 0], [0, 0, d]),
        quad([ax, ay, bz], [w, 0, 0], [0, h, 0]),
        quad([ax, ay, az], [0, h, 0], [w, 0, 0]),
    ]


# (name, material, quads); the room's fronts face inwards.
MESHES = [
    ("floor", 0, [quad([-1, -1, -1], [0, 0, 2], [2, 0, 0])]),
    ("ceiling", 0, [quad([-1, 1, -1], [2, 0, 0], [0, 0, 2])]),
    ("back", 0, [quad([-1, -1, -1], [2, 0, 0], [0, 2, 0])]),
    ("front", 0, [quad([-1, -1, 1], [0, 2, 0], [2, 0, 0])]),
    ("red-wall", 1, [quad([-1, -1, -1], [0, 2, 0], [0, 0, 2])]),
    ("green-wall", 2, [quad([1, -1, -1], [0, 0, 2], [0, 2, 0])]),
    ("block", 0, cube([0.15, -1, -0.6], [0.6, -0.35, -0.15])),
    ("lamp", 3, [quad([-0.2, 0.8, -0.6], [0, 0, 0.4], [0.4, 0, 0])]),
]

MATERIALS = [
    {"name": "white", "pbrMetallicRoughness": {"baseColorFactor": [0.75, 0.75, 0.75, 1], "metallicFactor": 0}},
    {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.63, 0.065, 0.05, 1], "metallicFactor": 0}},
    {"name": "green", "pbrMetallicRoughness": {"baseColorFactor": [0.14, 0.45, 0.091, 1], "metallicFactor": 0}},
    {
        "name": "lamp",
        "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0},
        "emissiveFactor": [1, 1, 1],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40}},
    },
]


def main():
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []

    def add(data, fmt, count, kind, target, minmax=None):
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        acc = {"bufferView": len(views) - 1, "componentType": fmt, "count": count, "type": kind}
        if minmax:
            acc["min"], acc["max"] = minmax
        accessors.append(acc)
        return len(accessors) - 1

    for name, material, quads in MESHES:
        positions, normals, indices = [], [], []
        for corners, ns, idx in quads:
            base = len(positions)
            positions += corners
            normals += ns
            indices += [base + i for i in idx]
        flat = [x for p in positions for x in p]
        lo = [min(p[i] for p in positions) for i in range(3)]
        hi = [max(p[i] for p in positions) for i in range(3)]
        pos = add(struct.pack(f"<{len(flat)}f", *flat), 5126, len(positions), "VEC3", 34962, (lo, hi))
        nflat = [x for n in normals for x in n]
        nor = add(struct.pack(f"<{len(nflat)}f", *nflat), 5126, len(normals), "VEC3", 34962)
        ind = add(struct.pack(f"<{len(indices)}I", *indices), 5125, len(indices), "SCALAR", 34963)
        meshes.append({"name": name, "primitives": [
            {"attributes": {"POSITION": pos, "NORMAL": nor}, "indices": ind, "mode": 4, "material": material}]})
        nodes.append({"name": name, "mesh": len(meshes) - 1})
    nodes.append({"name": "camera", "camera": 0, "translation": [0.0, -0.1, 0.95]})
    gltf = {
        "asset": {"version": "2.0", "generator": "scenes/make_lamp.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "lamp", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [{"type": "perspective", "name": "camera",
                     "perspective": {"yfov": 1.2, "aspectRatio": 1.0, "znear": 0.001, "zfar": 100.0}}],
        "meshes": meshes,
        "materials": MATERIALS,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    }
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lamp.gltf")
    with open(out, "w") as f:
        json.dump(gltf, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()

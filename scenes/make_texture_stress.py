#!/usr/bin/env python3
"""Writes a texture stress scene: N quads, each with a material whose base colour texture is an
image of its own (all read from one SIZE x SIZE PNG file, so each image is decoded separately).

    python3 scenes/make_texture_stress.py OUT_DIR [N] [SIZE]     (default 50 textures of 4096²)
    pathwave render OUT_DIR/texture_stress.gltf --backend vulkan --spp 4 -o stress.exr

50 textures of 4096² hold 3.1 GiB of RGBA8 texels: what issue 15 asks the GPU's texel tables to
hold (BENCHMARKS.md has the figures). Standard library only.
"""
import base64
import json
import os
import struct
import sys
import zlib


def gradient_png(size):
    line = bytes(c for x in range(size) for c in ((x * 255) // (size - 1), 128, 255 - (x * 255) // (size - 1)))
    raw = b"".join(b"\x00" + line for _ in range(size))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 1)) + chunk(b"IEND", b"")


def main():
    out = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    size = int(sys.argv[3]) if len(sys.argv) > 3 else 4096
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "gradient.png"), "wb") as f:
        f.write(gradient_png(size))
    blob, views, accessors, meshes = bytearray(), [], [], []

    def add(data, **acc):
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob.extend(data)
        while len(blob) % 4:
            blob.append(0)
        accessors.append(dict(bufferView=len(views) - 1, **acc))
        return len(accessors) - 1
    for i in range(n):
        x, y = (i % 10) * 1.1, (i // 10) * 1.1
        p = [[x, y, 0], [x + 1, y, 0], [x + 1, y + 1, 0], [x, y + 1, 0]]
        pos = add(struct.pack("<12f", *[c for v in p for c in v]), componentType=5126, count=4, type="VEC3",
                  min=[x, y, 0], max=[x + 1, y + 1, 0])
        uv = add(struct.pack("<8f", 0, 1, 1, 1, 1, 0, 0, 0), componentType=5126, count=4, type="VEC2")
        idx = add(struct.pack("<6H", 0, 1, 2, 0, 2, 3), componentType=5123, count=6, type="SCALAR")
        meshes.append({"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx,
                                       "material": i}]})
    gltf = {
        "asset": {"version": "2.0", "generator": "scenes/make_texture_stress.py"},
        "scene": 0,
        "scenes": [{"nodes": list(range(n))}],
        "nodes": [{"mesh": i} for i in range(n)],
        "meshes": meshes,
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": i}, "metallicFactor": 0}}
                      for i in range(n)],
        "textures": [{"source": i} for i in range(n)],
        "images": [{"uri": "gradient.png"} for _ in range(n)],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    }
    with open(os.path.join(out, "texture_stress.gltf"), "w") as f:
        json.dump(gltf, f)


if __name__ == "__main__":
    main()

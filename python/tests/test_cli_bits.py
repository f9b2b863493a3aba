"""With the same seed and settings a Python render is the CLI's, bit for bit: its sums, its
image and the EXR part it saves, on the CPU and on Vulkan, for every integrator."""

import subprocess

import numpy as np
import pytest

import pathwave
from conftest import repo

SIZE, SPP, SEED = 24, 4, 7


# vcm with its merging options: Python's keywords are the CLI's options.
MERGING = (["--merge-radius", "0.05", "--merge-alpha", "0.5"],
           dict(merge_radius=0.05, merge_alpha=0.5))


@pytest.mark.parametrize("integrator, options", [
    ("path", ([], {})), ("light", ([], {})), ("bdpt", ([], {})), ("vcm", MERGING)])
def test_python_render_is_the_cli_render(tmp_path, cli, backend, integrator, options):
    out = tmp_path / "cli.exr"
    subprocess.run(
        [cli, "render", repo("scenes/cornell.gltf"), "--integrator", integrator,
         "--backend", backend, "--spp", str(SPP), "--width", str(SIZE), "--height", str(SIZE),
         "--seed", str(SEED), "--output", str(out), *options[0]],
        check=True, capture_output=True,
    )
    from_cli = pathwave.read(out)
    img = pathwave.render(repo("scenes/cornell.gltf"), backend=backend, integrator=integrator,
                          spp=SPP, width=SIZE, height=SIZE, seed=SEED, aovs=(), **options[1])
    assert img.stats["backend"] == backend
    assert np.array_equal(img.sums, from_cli.sums)
    assert np.array_equal(img.rgb.view(np.uint32), from_cli.rgb.view(np.uint32))
    # The part it saves is one the CLI reads back to the same sums, and merges.
    img.save(tmp_path / "py.exr")
    assert np.array_equal(pathwave.read(tmp_path / "py.exr").sums, from_cli.sums)
    info = pathwave.read(tmp_path / "py.exr").info
    assert info["settings"] == from_cli.info["settings"]
    assert info["scene_hash"] == from_cli.info["scene_hash"]


def test_parts_from_python_merge_with_the_cli(tmp_path, cli, cornell):
    r = pathwave.Renderer(cornell)
    whole = r.render(spp=6, width=SIZE, height=SIZE, seed=SEED, aovs=("albedo",))
    a = r.render(samples=range(0, 2), spp=6, width=SIZE, height=SIZE, seed=SEED, aovs=("albedo",))
    b = r.render(samples=(2, 6), width=SIZE, height=SIZE, seed=SEED, aovs=("albedo",))
    merged = pathwave.merge([a, b])
    assert merged.samples == (0, 6)
    assert np.array_equal(merged.sums, whole.sums)
    assert np.array_equal(merged.aov("albedo"), whole.aov("albedo"))
    a.save(tmp_path / "a.exr")
    b.save(tmp_path / "b.exr")
    subprocess.run([cli, "merge", str(tmp_path / "a.exr"), str(tmp_path / "b.exr"),
                    "-o", str(tmp_path / "m.exr")], check=True, capture_output=True)
    assert np.array_equal(pathwave.read(tmp_path / "m.exr").sums, whole.sums)
    with pytest.raises(ValueError, match="overlap|missing"):
        pathwave.merge([a, a])


def test_png_is_the_cli_png(tmp_path, cli):
    subprocess.run(
        [cli, "render", repo("scenes/cornell.gltf"), "--backend", "cpu", "--spp", "2",
         "--width", "16", "--height", "16", "--exposure", "0.5", "--tonemap", "clamp",
         "--output", str(tmp_path / "cli.png")],
        check=True, capture_output=True,
    )
    img = pathwave.render(repo("scenes/cornell.gltf"), backend="cpu", spp=2, width=16, height=16)
    img.save(tmp_path / "py.png", tonemap="clamp", exposure=0.5)
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    assert img._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"


def test_stats_are_the_cli_stats(tmp_path, cli, backend):
    subprocess.run(
        [cli, "render", repo("scenes/cornell.gltf"), "--backend", backend, "--spp", "2",
         "--width", "16", "--height", "16", "--output", str(tmp_path / "c.exr"),
         "--stats", str(tmp_path / "c.json")],
        check=True, capture_output=True,
    )
    import json
    want = json.loads((tmp_path / "c.json").read_text())
    got = pathwave.render(repo("scenes/cornell.gltf"), backend=backend, spp=2, width=16,
                          height=16, aovs=()).stats
    assert list(got) == list(want)
    for key in ["scene", "integrator", "backend", "spp", "sample_range", "ending", "max_depth",
                "seed", "sampler", "resolution", "triangles", "bvh_nodes", "rays_traced",
                "invalid_samples", "saturated"]:
        assert got[key] == want[key], key
    if backend == "vulkan":
        assert list(got["gpu"]) == list(want["gpu"])

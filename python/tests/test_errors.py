"""Every bad input raises its exception with a message that names what is wrong."""

import json

import numpy as np
import pytest

import pathwave
from conftest import repo


@pytest.fixture(scope="module")
def renderer(cornell):
    return pathwave.Renderer(cornell, backend="cpu")


@pytest.mark.parametrize("kwargs, match", [
    (dict(integrator="photon"), r"integrator: unknown integrator 'photon' \(path, light, bdpt, vcm, bpm or ppm\)"),
    (dict(spp=0), r"spp: must be at least 1 \(got 0\)"),
    (dict(width=-4), r"width: must be at least 1 \(got -4\)"),
    (dict(height=0), r"height: must be at least 1"),
    (dict(max_depth=0), r"max_depth: must be at least 1, or -1"),
    (dict(seed=-1), r"seed: -1 is not in 0..2\^32"),
    (dict(samples=(4, 2)), r"samples: give range"),
    (dict(samples=range(0, 8, 2)), r"samples: give range"),
    (dict(aovs=("albedo", "motion")), r"aovs: unknown AOV 'motion'"),
    (dict(sampler="halton"), r"sampler: unknown sampler 'halton'"),
    (dict(background=(1, -1, 0)), r"background: -1 is not a non-negative radiance"),
    (dict(background=1, environment=1), r"background: give environment or background"),
    (dict(camera=3), r"camera: no camera 3: the file has camera"),
    (dict(camera="top"), r"camera: no camera named 'top'"),
    (dict(variance=True, aovs=("depth",)), r"aovs: a render with variance keeps no AOVs"),
    (dict(variance=True, batches=1), r"batches: must be at least 2"),
    (dict(variance=True, spp=10, batches=4), r"batches that divide its samples"),
    (dict(integrator="vcm", merge_radius=0.0), r"merge_radius: must be a positive length"),
    (dict(integrator="vcm", merge_radius=float("nan")), r"merge_radius: must be a positive"),
    (dict(integrator="vcm", merge_alpha=1.5), r"merge_alpha: must be in \(0, 1\] \(got 1.5\)"),
    (dict(integrator="bpm", light_paths=0), r"light_paths: must be at least 1"),
])
def test_bad_render_arguments(renderer, kwargs, match):
    with pytest.raises(ValueError, match=match):
        renderer.render(**{"width": 8, "height": 8, "spp": 4, **kwargs})


def test_bad_renderer_and_camera_arguments(cornell):
    with pytest.raises(ValueError, match=r"backend: unknown backend 'metal'"):
        pathwave.Renderer(cornell, backend="metal")
    with pytest.raises(ValueError, match=r"up: is parallel"):
        pathwave.Camera.look_at((0, 0, 1), (0, 0, 0), up=(0, 0, 1))
    with pytest.raises(ValueError, match=r"fov_y_degrees: 180"):
        pathwave.Camera.look_at((0, 0, 1), (0, 0, 0), fov_y_degrees=180)
    with pytest.raises(ValueError, match=r"target: is the origin"):
        pathwave.Camera.look_at((1, 2, 3), (1, 2, 3))
    with pytest.raises(TypeError, match="path_or_scene"):
        pathwave.render(42)


def test_no_such_device(cornell):
    with pytest.raises(pathwave.DeviceError, match="Vulkan"):
        pathwave.Renderer(cornell, backend="vulkan", device="no such device anywhere")


def test_missing_and_broken_scenes(tmp_path):
    with pytest.raises(pathwave.SceneError) as e:
        pathwave.load(tmp_path / "missing.gltf")
    assert e.value.file.endswith("missing.gltf") and "cannot read" in e.value.why
    broken = tmp_path / "broken.gltf"
    broken.write_text('{"asset": {"version": "2.0"}, "meshes": [')
    with pytest.raises(pathwave.SceneError, match="broken.gltf"):
        pathwave.load(broken)
    # A primitive whose POSITION accessor does not exist: the element is named.
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}
    bad = tmp_path / "bad.gltf"
    bad.write_text(json.dumps(doc))
    with pytest.raises(pathwave.SceneError) as e:
        pathwave.load(bad)
    assert e.value.file == str(bad) and e.value.why and str(e.value).startswith(str(bad))


def test_the_bad_corpus_never_crashes():
    # tests/data/bad: files the fuzzer found crashing the loader once; now clear outcomes.
    from pathlib import Path
    for case in sorted(Path(repo("tests/data/bad")).glob("*/case.gltf")):
        try:
            scene = pathwave.load(case)
        except pathwave.SceneError as e:
            assert e.file == str(case) and e.why
        else:
            assert scene.warnings, case
            pathwave.Renderer(scene, backend="cpu").render(spp=1, width=8, height=8)


def test_bad_images(tmp_path):
    with pytest.raises(OSError, match="missing.exr"):
        pathwave.read(tmp_path / "missing.exr")
    (tmp_path / "junk.exr").write_bytes(b"not an exr")
    with pytest.raises(ValueError, match="junk.exr"):
        pathwave.read(tmp_path / "junk.exr")
    img = pathwave.render(repo("scenes/cornell.gltf"), backend="cpu", spp=1, width=8, height=8)
    with pytest.raises(ValueError, match="tonemap: unknown tone mapping 'aces'"):
        img.save(tmp_path / "x.png", tonemap="aces")
    with pytest.raises(ValueError, match="must end in .exr or .png"):
        img.save(tmp_path / "x.jpg")
    with pytest.raises(ValueError, match="alpha: must lie between 0 and 1"):
        pathwave.compare(img, img, alpha=2)
    with pytest.raises(ValueError, match="reference: image sizes differ"):
        pathwave.compare(img, np.zeros((4, 8, 3)))
    with pytest.raises(ValueError, match=r"candidate: pixel \(1, 0\) is not finite"):
        bad = img.rgb.copy()
        bad[0, 1, 2] = np.nan
        pathwave.compare(bad, img)
    with pytest.raises(ValueError, match="parts: part 0 is a plain image"):
        plain = tmp_path / "plain.exr"
        pathwave.testing._pathwave.save_array(img.rgb, plain)
        pathwave.merge([pathwave.read(plain)])

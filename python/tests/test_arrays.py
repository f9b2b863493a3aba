"""Images as numpy arrays: shapes, dtypes, row 0 at the top, AOVs, cameras."""

import numpy as np
import pytest

import pathwave
from conftest import repo


def test_shape_dtype_and_orientation(cornell, backend):
    r = pathwave.Renderer(cornell, backend=backend)
    wide = r.render(spp=2, width=48, height=32)
    assert wide.rgb.shape == (32, 48, 3) and wide.rgb.dtype == np.float32
    assert (wide.width, wide.height) == (48, 32) and wide.aov("depth").shape == (32, 48)
    # The Cornell box: its left wall is red, its right wall green, its light in the ceiling.
    img = r.render(spp=16, width=32, height=32)
    rgb = img.rgb
    assert not rgb.flags.writeable
    assert np.array_equal(np.asarray(img), rgb)
    left, right = rgb[10:22, 1:5].mean(axis=(0, 1)), rgb[10:22, 26:31].mean(axis=(0, 1))
    assert left[0] > 3 * left[1] and right[1] > 1.5 * right[0], (left, right)
    # The brightest row is in the top quarter: the light, seen directly.
    assert rgb.sum(axis=(1, 2)).argmax() < 8


def test_aovs(cornell, backend):
    img = pathwave.Renderer(cornell, backend=backend).render(spp=4, width=32, height=32)
    assert img.aovs == ["albedo", "normal", "depth"]
    albedo, normal, depth = img.aov("albedo"), img.aov("normal"), img.aov("depth")
    assert albedo.shape == (32, 32, 3) and normal.shape == (32, 32, 3) and depth.shape == (32, 32)
    assert albedo.dtype == np.float32
    wall = albedo[16, 1]
    assert wall[0] > 2 * wall[1], wall                # the red wall's base colour
    floor = normal[-2, 16]
    assert floor[1] > 0.9, floor                      # the floor faces up
    assert depth[16, 16] > depth[16, 2] > 0 and depth[0, 0] == 0  # the back wall is farther
    plain = pathwave.Renderer(cornell, backend=backend).render(spp=4, width=32, height=32, aovs=())
    assert plain.aovs == []
    with pytest.raises(KeyError, match="albedo"):
        plain.aov("albedo")
    only = pathwave.Renderer(cornell, backend=backend).render(spp=4, width=32, height=32,
                                                             aovs=["depth"])
    assert only.aovs == ["depth"] and np.array_equal(only.aov("depth"), depth)
    assert np.array_equal(only.sums, img.sums)       # AOVs do not change the image


def test_cameras(cornell, backend):
    assert [c.name for c in cornell.cameras] == ["camera"]
    r = pathwave.Renderer(cornell, backend=backend)
    first = r.render(spp=2, width=16, height=16, aovs=())
    assert np.array_equal(r.render(spp=2, width=16, height=16, aovs=(), camera=0).sums, first.sums)
    assert np.array_equal(r.render(spp=2, width=16, height=16, aovs=(), camera="camera").sums,
                          first.sums)
    c = cornell.camera
    back = pathwave.Camera.look_at(c.position, (0, 0, 0), fov_y_degrees=c.fov_y_degrees)
    assert back.fov_y_degrees == pytest.approx(c.fov_y_degrees, rel=1e-5)
    moved = pathwave.Camera.look_at((0.3, 0.2, 3.5), (0, 0, 0))
    other = r.render(spp=2, width=16, height=16, aovs=(), camera=moved)
    assert not np.array_equal(other.sums, first.sums)
    # The same camera set on a Scene renders the same image as the render's camera= does.
    s = pathwave.load(repo("scenes/cornell.gltf"))
    s.camera = moved
    assert np.array_equal(
        pathwave.Renderer(s, backend=backend).render(spp=2, width=16, height=16, aovs=()).sums,
        other.sums)
    r.camera = moved
    assert np.array_equal(r.render(spp=2, width=16, height=16, aovs=()).sums, other.sums)
    r.camera = None
    assert np.array_equal(r.render(spp=2, width=16, height=16, aovs=()).sums, first.sums)


def test_environment_and_background(backend):
    box = pathwave.load(repo("tests/data/models/Box/glTF-Binary/Box.glb"))
    r = pathwave.Renderer(box, backend=backend)
    white = r.render(spp=2, width=16, height=16, aovs=())          # the default white sky
    red = r.render(spp=2, width=16, height=16, aovs=(), background=(1, 0, 0))
    assert red.rgb[..., 1:].max() == 0 and red.rgb[0, 0, 0] == pytest.approx(1)
    # For that render only: the next one without lights of its own has the scene's again.
    assert np.array_equal(r.render(spp=2, width=16, height=16, aovs=()).sums, white.sums)
    if backend == "cpu":  # each change of lights compiles the GPU's kernels again
        twice = r.render(spp=2, width=16, height=16, aovs=(), environment=2.0)
        assert twice.rgb[0, 0] == pytest.approx([2, 2, 2])
        sky = r.render(spp=2, width=16, height=16, aovs=(),
                       environment=repo("tests/data/reference/sky_env.exr"),
                       environment_rotation=90)
        assert sky.rgb.mean() > 0 and not np.array_equal(sky.sums, white.sums)


def test_variance(cornell):
    img = pathwave.Renderer(cornell, backend="cpu").render(spp=8, width=16, height=16,
                                                           variance=True, batches=4)
    assert img.variance.shape == (16, 16, 3) and img.batches == 4
    assert (img.variance >= 0).all() and img.variance.mean() > 0
    assert img.aovs == []

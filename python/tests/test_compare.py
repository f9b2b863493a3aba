"""`pathwave.compare` and `pathwave.testing.assert_images_match` against the shared Mitsuba
reference of the Cornell box (tests/data/reference, 256x256, 16384 spp): an independent
correct render passes; a red/blue swap, a 2% gain and a +15% block each fail, naming it."""

import numpy as np
import pytest

import pathwave
from conftest import repo
from pathwave.testing import assert_images_match

REFERENCE = repo("tests/data/reference/cornell_path_d8.exr")


@pytest.fixture(scope="module")
def reference():
    # Half the resolution: the mean of 2x2 pixels of a box-filtered image is the pixel of the
    # same camera at half the size, and the variance of that mean a quarter of theirs.
    ref = pathwave.read(REFERENCE).rgb.reshape(128, 2, 128, 2, 3).mean(axis=(1, 3))
    var = pathwave.read(REFERENCE.replace(".exr", "_var.exr")).rgb
    var = var.reshape(128, 2, 128, 2, 3).mean(axis=(1, 3)) / 4
    return ref, var


@pytest.fixture(scope="module")
def render():
    # The CPU reference renderer, an independent estimate (its own sampler and code).
    scene = pathwave.load(repo("tests/data/reference/cornell.gltf"))
    return pathwave.Renderer(scene, backend="cpu").render(
        spp=128, width=128, height=128, seed=6, variance=True, batches=16)


def test_a_correct_render_matches_mitsuba(render, reference, tmp_path):
    ref, var = reference
    report = assert_images_match(render, ref, var, reference_batches=16, max_outside=1e-3,
                                 output_dir=tmp_path)
    assert report.passed and report.z_test["tested"] > 40000
    assert abs(report.mean_error[0]) < 0.01
    assert not list(tmp_path.iterdir())  # nothing written when it passes


def broken(render, how):
    rgb = render.rgb.copy()
    if how == "swap":
        rgb = rgb[..., ::-1].copy()
    elif how == "gain":
        rgb *= 1.02
    elif how == "block":
        rgb[48:64, 64:80] *= 1.15
    return rgb


@pytest.mark.parametrize("how, says", [
    ("swap", r"mean error \d+\.\d+ in [RB]"),
    ("gain", r"mean error 0\.0(19|20|21)\d* in [RGB] \(mean ratio 1\.0"),
    ("block", r"worst 16x16 block error 0\.1[45]\d* in [RGB] at \(64, 48\) > 0\.05"),
])
def test_broken_images_fail_and_are_written(render, reference, tmp_path, how, says):
    ref, var = reference
    with pytest.raises(AssertionError, match=says) as e:
        assert_images_match(broken(render, how), ref, var, candidate_variance=render,
                            reference_batches=16, max_outside=1e-3, output_dir=tmp_path)
    assert str(tmp_path) in str(e.value)
    for name in ["candidate.exr", "reference.exr", "heatmap.png"]:
        assert (tmp_path / name).stat().st_size > 0, name
    assert pathwave.read(tmp_path / "candidate.exr").rgb.shape == (128, 128, 3)


def test_compare_report_and_paths(render, tmp_path):
    render.save(tmp_path / "a.exr")
    same = pathwave.compare(tmp_path / "a.exr", render, max_mean_err=0, max_block_err=0,
                            max_rel_mse=0)
    assert same.passed and bool(same) and same.mean_ratio == (1.0, 1.0, 1.0)
    assert "agree: every bound given holds" in str(same)
    # A reference given as NAME.exr brings NAME_var.exr along, as `pathwave diff` does.
    itself = pathwave.compare(REFERENCE, REFERENCE)
    assert itself.z_test is not None and itself.passed
    half = pathwave.compare(render.rgb * 0.5, render, max_mean_err=0.01)
    assert not half.passed and half.failures[0].startswith("mean error 0.5")
    assert half.worst_block[1] in ("R", "G", "B")

"""`pathwave.load`'s keywords: a material variant (KHR_materials_variants) and a time."""

import json
import math
import shutil

import numpy as np
import pytest

import pathwave
from conftest import repo


@pytest.fixture(scope="module")
def variants_scene(tmp_path_factory):
    """The Cornell box with variants "red-floor" (the floor takes the red material) and
    "unmapped" (maps nothing)."""
    d = tmp_path_factory.mktemp("variants")
    shutil.copy(repo("scenes/cornell.bin"), d / "cornell.bin")
    doc = json.loads(open(repo("scenes/cornell.gltf")).read())
    doc["extensionsUsed"] = doc.get("extensionsUsed", []) + ["KHR_materials_variants"]
    doc["extensions"] = {
        "KHR_materials_variants": {"variants": [{"name": "red-floor"}, {"name": "unmapped"}]}
    }
    doc["meshes"][1]["primitives"][0]["extensions"] = {
        "KHR_materials_variants": {"mappings": [{"material": 2, "variants": [0]}]}
    }
    path = d / "variants.gltf"
    path.write_text(json.dumps(doc))
    return str(path)


def green(scene):
    img = pathwave.render(scene, backend="cpu", width=16, height=16, spp=2, seed=3)
    return float(np.asarray(img.rgb)[..., 1].sum())


def test_a_variant_changes_its_mapped_materials(variants_scene):
    default = pathwave.load(variants_scene)
    red = pathwave.load(variants_scene, variant="red-floor")
    unmapped = pathwave.load(variants_scene, variant="unmapped", time=0.0)
    assert red.triangles == default.triangles
    assert green(unmapped) == green(default)
    assert green(red) < green(default)


def test_an_unknown_variant_is_a_value_error_listing_the_variants(variants_scene):
    with pytest.raises(ValueError, match=r"no variant 'blue': the file's variants are "
                                         r"'red-floor', 'unmapped'"):
        pathwave.load(variants_scene, variant="blue")
    with pytest.raises(ValueError, match=r"no variant 'blue'.*no material variants"):
        pathwave.load(repo("scenes/cornell.gltf"), variant="blue")


@pytest.mark.parametrize("time", [-1.0, math.nan, math.inf])
def test_a_time_that_is_negative_or_not_finite_is_a_value_error(time):
    with pytest.raises(ValueError, match=r"time .* is not a finite, non-negative number"):
        pathwave.load(repo("scenes/cornell.gltf"), time=time)


def test_the_keywords_are_keywords():
    with pytest.raises(TypeError):
        pathwave.load(repo("scenes/cornell.gltf"), "red-floor")

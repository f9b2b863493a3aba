"""`pathwave explain --json` writes what docs/explain.schema.json describes: the real command's
output, for every integrator it explains, on the repository's scenes, at several pixels and
samples, and its --top array; the schema names every field of the Rust structs it documents, and
fails documents that are not the format. Needs the `pathwave` command (the `cli` fixture) and
jsonschema; where jsonschema is missing the tests are skipped, and fail where
PATHWAVE_REQUIRE_CLI is set (as .ci/run sets it)."""

import copy
import functools
import json
import re
import subprocess
import tempfile
from pathlib import Path

import pytest

from conftest import _not_run, repo

try:
    from jsonschema.validators import Draft202012Validator
except ImportError:  # jsonschema missing, or older than 4.0 (no draft 2020-12)
    Draft202012Validator = None

SCHEMA = Path(repo("docs/explain.schema.json"))
SIZE = ["--width", "16", "--height", "16"]
SPP = 4
SCENES = ["scenes/cornell.gltf", "scenes/lamp.gltf", "tests/data/reference/glass_mirror.gltf",
          "tests/data/scenes/smooth_env.gltf", "tests/data/scenes/punctual_mirror.gltf"]
# Together these reach every vertex kind, lobe, measure and sampler the schema names for path
# and light tracing (test_the_runs_reach_every_value checks that they still do).
PIXELS = [(2, 3), (8, 8), (12, 5), (5, 13), (15, 15)]
SAMPLES = [0, 3]
# The bidirectional estimators build many paths a sample (and vertex merging rebuilds its
# iteration for each): two samples a scene.
FEW = [((8, 8), 0), ((5, 13), 3)]
INTEGRATORS = ["path", "light", "bdpt", "vcm", "bpm", "ppm"]
# Serialised by serde with its defaults: each struct's fields are its JSON object's.
STRUCTS = ["Explanation", "MergeIteration", "Vertex", "Segment", "Factor", "PathTerm",
           "StrategyWeight", "TopPath"]


@functools.lru_cache(maxsize=None)
def _schema():
    return json.loads(SCHEMA.read_text())


@pytest.fixture(scope="module")
def validator():
    if Draft202012Validator is None:
        _not_run("explain schema", "jsonschema (4.0 or later) is not installed "
                 "(pip install jsonschema)", "PATHWAVE_REQUIRE_CLI")
    Draft202012Validator.check_schema(_schema())
    return Draft202012Validator(_schema())


def _validator_for(definition):
    """A validator of one of the schema's $defs alone (its errors name the field at fault, where
    the top level's oneOf only says that neither document matched)."""
    schema = {k: v for k, v in _schema().items() if k != "oneOf"}
    schema["$ref"] = f"#/$defs/{definition}"
    return Draft202012Validator(schema)


def assert_valid(validator, doc, definition, what):
    errors = sorted(_validator_for(definition).iter_errors(doc), key=lambda e: list(e.path))
    if errors:
        shown = "\n".join(f"  {e.json_path}: {e.message[:300]}" for e in errors[:10])
        pytest.fail(f"{what}: {len(errors)} disagreement(s) with {definition} in "
                    f"docs/explain.schema.json:\n{shown}")
    validator.validate(doc)  # the top level's oneOf takes it too


@functools.lru_cache(maxsize=None)
def _explain(cli, *args):
    """`pathwave explain ARGS --json FILE`: (the document or None, the command's stderr)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "explain.json"
        run = subprocess.run([cli, "explain", *args, "--json", str(out)],
                             capture_output=True, text=True, timeout=60)
        if run.returncode != 0:
            return None, run.stderr.strip()
        return json.loads(out.read_text()), run.stderr.strip()


def _sample(cli, scene, integrator, pixel, sample):
    return _explain(cli, repo(scene), "--integrator", integrator, "--pixel", f"{pixel[0]},{pixel[1]}",
                    "--sample", str(sample), "--spp", str(SPP), *SIZE)


def _documents(cli, scene, integrator):
    """Each pixel's and sample's explanation."""
    docs = []
    cases = [(p, s) for p in PIXELS for s in SAMPLES] if integrator in ("path", "light") else FEW
    for pixel, sample in cases:
        doc, stderr = _sample(cli, scene, integrator, pixel, sample)
        assert doc is not None, f"explain {scene} --integrator {integrator} --pixel " \
                                f"{pixel} --sample {sample} failed: {stderr}"
        docs.append((pixel, sample, doc))
    return docs


def test_the_schema_is_draft_2020_12_and_complete():
    """Valid draft 2020-12; every object closed, every field required and described."""
    if Draft202012Validator is None:
        _not_run("explain schema", "jsonschema (4.0 or later) is not installed "
                 "(pip install jsonschema)", "PATHWAVE_REQUIRE_CLI")
    schema = _schema()
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    for name in STRUCTS:
        d = schema["$defs"][name]
        assert d["type"] == "object" and d["additionalProperties"] is False, name
        assert sorted(d["required"]) == sorted(d["properties"]), name
        for field, spec in d["properties"].items():
            assert spec.get("description"), f"{name}.{field} has no description"


def test_the_schema_names_the_rust_fields():
    """Each serialised struct in src/explain/mod.rs has the schema's fields, no more, no fewer
    (serde's defaults: the JSON names are the Rust names)."""
    source = Path(repo("src/explain/mod.rs"))
    if not source.is_file():
        pytest.skip("src/explain/mod.rs is not here (an installed package's tests)")
    text = source.read_text()
    for name in STRUCTS:
        m = re.search(r"#\[derive\([^)]*\bSerialize\b[^)]*\)\]\s*pub struct " + name
                      + r"\s*\{(.*?)\n\}", text, re.S)
        assert m, f"no serialised struct {name} in src/explain/mod.rs"
        assert "#[serde" not in m.group(0), f"{name} has serde attributes: check the schema"
        fields = re.findall(r"^\s*pub\s+(\w+)\s*:", m.group(1), re.M)
        assert sorted(fields) == sorted(_schema()["$defs"][name]["properties"]), name


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("scene", SCENES)
def test_explanations_match_the_schema(cli, validator, scene, integrator):
    for pixel, sample, doc in _documents(cli, scene, integrator):
        what = f"explain {scene} --integrator {integrator} --pixel {pixel} --sample {sample}"
        assert_valid(validator, doc, "Explanation", what)
        assert (doc["integrator"], doc["pixel"], doc["sample"], doc["spp"]) == \
            (integrator, list(pixel), sample, SPP), what


@pytest.mark.parametrize("scene", ["scenes/cornell.gltf", "tests/data/reference/glass_mirror.gltf"])
def test_top_paths_match_the_schema(cli, validator, scene):
    doc, stderr = _explain(cli, repo(scene), "--pixel", "8,8", "--spp", "8", *SIZE,
                           "--top", "3", "--samples", "8")
    assert doc is not None, f"explain {scene} --top 3 --samples 8 failed: {stderr}"
    assert isinstance(doc, list) and 1 <= len(doc) <= 3
    assert_valid(validator, doc, "TopPaths", f"explain {scene} --top 3 --samples 8")
    brightness = [sum(p["path"]["contribution"]) for p in doc]
    assert brightness == sorted(brightness, reverse=True)


def test_the_runs_reach_every_value(cli, validator):
    """The scenes, pixels and samples above exercise each value the schema names, so that a
    change in any of them is seen (if this fails after a change to the sampler, pick other
    pixels)."""
    seen = {}

    def saw(key, value):
        seen.setdefault(key, set()).add(value)

    for scene in SCENES:
        for integrator in ["path", "light", "bdpt", "vcm"]:
            for _, _, doc in _documents(cli, scene, integrator):
                saw("film_position", doc["film_position"] is None)
                for v in doc["vertices"]:
                    saw("Vertex.kind", v["kind"])
                    saw("Vertex.lobe", v["lobe"])
                for p in doc["paths"]:
                    saw("PathTerm.strategy", p["strategy"])
                    saw("splat_pixel", p["splat_pixel"] is None)
                    for s in p["segments"]:
                        saw("Segment.subpath", s["subpath"])
                        saw("Segment.sampled_by", s["sampled_by"])
                        saw("Segment.measure", s["measure"])
                        saw("distance", s["distance"] is None)
                        saw("delta", s["delta"])
    expected = {
        "film_position": {True, False},
        "Vertex.kind": {"camera", "surface", "emitter", "environment", "punctual"},
        "Vertex.lobe": {None, "scattering", "delta reflection", "delta transmission"},
        "PathTerm.strategy": {"bsdf sampling", "next-event estimation", "light tracing",
                              "connection", "merge"},
        "splat_pixel": {True, False},
        "Segment.subpath": {"camera", "light", "connection", "merge"},
        "Segment.sampled_by": {"camera", "bsdf", "emission", "emission (a disk across the scene)",
                               "emitter", "connection", "merge"},
        "Segment.measure": {"area", "solid angle", "discrete", "connection", "merge"},
        "distance": {True, False},
        "delta": {True, False},
    }
    for key, values in expected.items():
        assert values <= seen.get(key, set()), f"{key}: never saw {values - seen.get(key, set())}"


def _drop(doc, *path):
    *parent, last = path
    for k in parent:
        doc = doc[k]
    del doc[last]


def _put(doc, value, *path):
    *parent, last = path
    for k in parent:
        doc = doc[k]
    doc[last] = value


# Each breaks one rule of the format: a field missing, one too many, a wrong type or value.
BROKEN = {
    "no spp": lambda d: _drop(d, "spp"),
    "no merging": lambda d: _drop(d, "merging"),
    "no pdf_area": lambda d: _drop(d, "paths", 0, "segments", 0, "pdf_area"),
    "no lobe": lambda d: _drop(d, "vertices", 0, "lobe"),
    "a field too many": lambda d: _put(d, 1, "extra"),
    "a vertex field too many": lambda d: _put(d, [0, 0, 1], "vertices", 0, "normal"),
    "a segment field too many": lambda d: _put(d, 0.5, "paths", 0, "segments", 0, "pdf"),
    "a string for p": lambda d: _put(d, "0.5", "paths", 0, "p"),
    "a string for a channel": lambda d: _put(d, "1", "contribution", 0),
    "NaN (serde's null) for g": lambda d: _put(d, None, "paths", 0, "segments", 0, "g"),
    "NaN (serde's null) in a position": lambda d: _put(d, None, "vertices", 0, "position", 1),
    "a fraction for a sample index": lambda d: _put(d, 0.5, "sample"),
    "a negative density": lambda d: _put(d, -1.0, "paths", 0, "segments", 0, "pdf_area"),
    "two channels": lambda d: _put(d, [1.0, 1.0], "paths", 0, "f"),
    "an unknown vertex kind": lambda d: _put(d, "lamp", "vertices", 0, "kind"),
    "an unknown measure": lambda d: _put(d, "volume", "paths", 0, "segments", 0, "measure"),
    "an unknown strategy": lambda d: _put(d, "photon mapping", "paths", 0, "mis", 0, "strategy"),
    "another format": lambda d: _put(d, "pathwave-explain/2", "format"),
    "an unknown integrator": lambda d: _put(d, "sppm", "integrator"),
    "a string for delta": lambda d: _put(d, "false", "paths", 0, "segments", 0, "delta"),
    "merging without its radius": lambda d: _put(d, {"light_paths": 256}, "merging"),
}


@pytest.mark.parametrize("how", BROKEN)
def test_the_schema_fails_broken_documents(cli, validator, how):
    doc, stderr = _sample(cli, "scenes/cornell.gltf", "path", (8, 8), 0)
    assert doc is not None, stderr
    assert doc["paths"] and doc["paths"][0]["segments"], "the document has no path to break"
    validator.validate(doc)
    broken = copy.deepcopy(doc)
    BROKEN[how](broken)
    assert not validator.is_valid(broken), f"the schema takes a document with {how}"


def test_the_schema_fails_a_broken_top_path(cli, validator):
    doc, stderr = _explain(cli, repo("scenes/cornell.gltf"), "--pixel", "8,8", "--spp", "8", *SIZE,
                           "--top", "3", "--samples", "8")
    assert doc is not None, stderr
    validator.validate(doc)
    for breaks in [lambda d: _put(d, 0, 0, "rank"), lambda d: _drop(d, 0, "sample"),
                   lambda d: _drop(d, 0, "path", "weight"), lambda d: _put(d, doc[0]["path"], 0)]:
        broken = copy.deepcopy(doc)
        breaks(broken)
        assert not validator.is_valid(broken)

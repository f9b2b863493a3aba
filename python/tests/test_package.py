"""The package as a user meets it: docstrings, stubs, the wheel's ABI, the example script."""

import ast
import inspect
import os
import subprocess
import sys
from pathlib import Path

import pathwave
from conftest import REPO

PACKAGE = Path(pathwave.__file__).parent


def test_help_shows_docstrings():
    for obj in [pathwave, pathwave.load, pathwave.Renderer, pathwave.Renderer.render,
                pathwave.Image, pathwave.Image.save, pathwave.Camera.look_at, pathwave.compare,
                pathwave.merge, pathwave.read, pathwave.render, pathwave.SceneError,
                pathwave.testing.assert_images_match]:
        assert obj.__doc__ and len(obj.__doc__) > 40, obj
    assert "on_progress" in pathwave.Renderer.render.__doc__
    assert "integrator" in pathwave.Renderer.render.__text_signature__


def test_stubs_cover_the_extension():
    assert (PACKAGE / "py.typed").exists()
    stub = ast.parse((PACKAGE / "_pathwave.pyi").read_text())
    declared = {n.name for n in stub.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    declared |= {t.id for n in stub.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    public = {n for n in dir(pathwave._pathwave) if not n.startswith("__") or n == "__version__"}
    assert public <= declared, public - declared
    for cls in ["Renderer", "Image", "Scene", "Camera", "Report"]:
        klass = next(n for n in stub.body if isinstance(n, ast.ClassDef) and n.name == cls)
        names = {n.name for n in klass.body if isinstance(n, ast.FunctionDef)}
        names |= {n.target.id for n in klass.body if isinstance(n, ast.AnnAssign)}
        real = {n for n in dir(getattr(pathwave, cls)) if not n.startswith("__")}
        assert real <= names | {"_repr_png_"}, (cls, real - names)


def test_the_extension_is_abi3():
    so = [p.name for p in PACKAGE.iterdir() if p.name.startswith("_pathwave")
          and p.suffix in (".so", ".pyd")]
    assert so and all("abi3" in n or n.endswith(".pyd") for n in so), so


def test_the_example_runs(tmp_path):
    env = dict(os.environ, PATHWAVE_EXAMPLE_SMALL="1")
    out = subprocess.run([sys.executable, str(REPO / "examples/python/tour.py"), str(tmp_path)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "turntable_00.png").exists() and (tmp_path / "cornell.exr").exists()
    assert "compare:" in out.stdout


def test_denoise_is_refused_clearly(monkeypatch, cornell):
    img = pathwave.Renderer(cornell, backend="cpu").render(spp=2, width=16, height=16)
    monkeypatch.setitem(sys.modules, "pyoidn", None)  # as if it were not installed
    import pytest
    with pytest.raises(ImportError, match="pip install pyoidn"):
        img.denoise()
    monkeypatch.undo()
    plain = pathwave.Renderer(cornell, backend="cpu").render(spp=2, width=16, height=16, aovs=())
    try:
        import pyoidn  # noqa: F401
    except ImportError:
        return
    with pytest.raises(ValueError, match="denoise: needs the albedo and normal AOVs"):
        plain.denoise()
    out = img.denoise()
    assert out.shape == (16, 16, 3) and plain.denoise(aovs=False).shape == (16, 16, 3)

"""What the Python tests share: the repository's files, the `pathwave` command, and the
repository's convention for tests that need a Vulkan device: skipped with a visible message
without one, failed when PATHWAVE_REQUIRE_GPU is set (as .ci/run sets it)."""

import os
import shutil
import sys
from pathlib import Path

import pytest

import pathwave

REPO = Path(__file__).resolve().parents[2]


def repo(rel: str) -> str:
    return str(REPO / rel)


def _not_run(what: str, why: str, require: str):
    if os.environ.get(require):
        pytest.fail(f"{require} is set but {why}")
    # Straight to the terminal, past pytest's capture, as the Rust tests' skip does.
    sys.__stderr__.write(f"NOT RUN ({what}): {why} (set {require} to make this a failure)\n")
    pytest.skip(why)


_HAS_VULKAN = None


def has_vulkan() -> bool:
    global _HAS_VULKAN
    if _HAS_VULKAN is None:
        _HAS_VULKAN = len(pathwave.devices()) > 0
    return _HAS_VULKAN


@pytest.fixture(params=["cpu", "vulkan"])
def backend(request):
    """Each backend in turn; "vulkan" only where a device is there (see the module doc)."""
    if request.param == "vulkan" and not has_vulkan():
        _not_run("GPU", "no Vulkan device", "PATHWAVE_REQUIRE_GPU")
    return request.param


@pytest.fixture
def vulkan():
    if not has_vulkan():
        _not_run("GPU", "no Vulkan device", "PATHWAVE_REQUIRE_GPU")
    return "vulkan"


@pytest.fixture(scope="session")
def cli():
    """The `pathwave` command: PATHWAVE_BIN, else target/release/pathwave (cargo test builds
    it), else one on PATH."""
    for candidate in [os.environ.get("PATHWAVE_BIN"), repo("target/release/pathwave"), shutil.which("pathwave")]:
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    _not_run("CLI", "the pathwave command is not built (cargo build --release)", "PATHWAVE_REQUIRE_CLI")


@pytest.fixture(scope="session")
def cornell():
    return pathwave.load(repo("scenes/cornell.gltf"))

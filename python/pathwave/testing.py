"""Image-diff assertions for pytest, with the statistics of `pathwave diff`.

    from pathwave.testing import assert_images_match
    assert_images_match(img, "reference.exr", max_mean_err=0.01, max_block_err=0.05)

On failure it raises AssertionError naming each bound broken (the channel, the block or
pixel, the figure) and writes the candidate, the reference and a heatmap of their difference.
"""

from __future__ import annotations

import getpass
import os
import re
import tempfile
from pathlib import Path
from typing import Any, Optional, Union

from . import _pathwave
from ._pathwave import Report, compare

__all__ = ["assert_images_match", "failure_dir"]

ImageLike = Any  # a pathwave.Image, a numpy array (H, W, 3), or an EXR path


def failure_dir(name: Optional[str] = None) -> Path:
    """The folder a failing comparison writes its images to: `PATHWAVE_TEST_OUTPUT` if set,
    else `pathwave-failures/<test>` beside pytest's temporary folders (its `pytest-of-<user>`
    root), named after the running test."""
    if name is None:
        current = os.environ.get("PYTEST_CURRENT_TEST", "images").split(" ")[0]
        name = current
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "images"
    root = os.environ.get("PATHWAVE_TEST_OUTPUT")
    if root:
        base = Path(root)
    else:
        base = Path(tempfile.gettempdir()) / f"pytest-of-{getpass.getuser()}" / "pathwave-failures"
    out = base / name
    out.mkdir(parents=True, exist_ok=True)
    return out


def assert_images_match(
    candidate: ImageLike,
    reference: ImageLike,
    reference_variance: Optional[ImageLike] = None,
    *,
    max_mean_err: Optional[float] = 0.01,
    max_block_err: Optional[float] = 0.05,
    max_rel_mse: Optional[float] = None,
    alpha: float = 0.01,
    max_outside: Optional[float] = None,
    candidate_variance: Optional[ImageLike] = None,
    reference_batches: Optional[int] = None,
    output_dir: Optional[Union[str, os.PathLike]] = None,
    name: Optional[str] = None,
) -> Report:
    """Asserts that `candidate` matches `reference` (each a `pathwave.Image`, a numpy array
    (H, W, 3) or an EXR path), with `pathwave.compare`: per-channel means within
    `max_mean_err` and 16x16 blocks within `max_block_err` (the bounds pathwave's own image
    tests use: 1% and 5%), relative MSE within `max_rel_mse` where given, and the per-pixel
    z-test at `alpha` where the reference's variance is known (`max_outside`: the fraction of
    pixel-channels allowed outside its bound instead).

    Returns the `Report`. On failure raises AssertionError with each bound broken and writes
    `candidate.exr`, `reference.exr` and `heatmap.png` into `output_dir` (default:
    `failure_dir()`), saying where.
    """
    report = compare(
        candidate,
        reference,
        reference_variance,
        max_mean_err=max_mean_err,
        max_block_err=max_block_err,
        max_rel_mse=max_rel_mse,
        alpha=alpha,
        max_outside=max_outside,
        candidate_variance=candidate_variance,
        reference_batches=reference_batches,
    )
    if report.passed:
        return report
    out = Path(output_dir) if output_dir is not None else failure_dir(name)
    out.mkdir(parents=True, exist_ok=True)
    _pathwave.save_array(candidate, out / "candidate.exr")
    _pathwave.save_array(reference, out / "reference.exr")
    label, top = _pathwave.write_heatmap(
        candidate,
        reference,
        out / "heatmap.png",
        reference_variance,
        alpha,
        candidate_variance,
    )
    lines = [f"images differ: {'; '.join(report.failures)}", str(report)]
    lines.append(
        f"candidate.exr, reference.exr and heatmap.png ({label}, scale 0 to {top:.4g}) "
        f"written to {out}"
    )
    raise AssertionError("\n".join(lines))

"""Where the tests find files: the repository root and the third-party assets folder.

The assets (ICT-FaceKit heads, OpenCV's stereo sample photos, ...) are not in the repository:
they live in ``WORKBENCH_ASSETS`` or, by default, ``../shared/assets`` beside the clone. A test
that needs one calls :func:`asset`, which skips the test when the file is absent, so the suite
runs (with skips) on a bare clone.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
"""The repository root (the folder holding ``workbench/``, ``tests/``, ``sample_rigs/``)."""

ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", REPO.parent / "shared" / "assets"))
"""The third-party assets folder."""


def asset(*parts: str) -> Path:
    """Path of a third-party asset under :data:`ASSETS`; skips the test when it is absent."""
    p = ASSETS.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"third-party asset {p} is absent (../shared/assets is not beside this clone)")
    return p

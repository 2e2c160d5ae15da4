"""Shared test fixtures: the third-party assets folder and small rigs/pipelines on disk."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", REPO.parent / "shared" / "assets"))


def asset(*parts: str) -> Path:
    """Path of a third-party asset under ../shared/assets; skips the test when it is absent."""
    p = ASSETS.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"third-party asset {p} is absent (../shared/assets is not beside this clone)")
    return p


@pytest.fixture
def assets() -> Path:
    if not ASSETS.is_dir():
        pytest.skip(f"third-party assets folder {ASSETS} is absent")
    return ASSETS

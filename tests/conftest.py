"""Shared test fixtures: the third-party assets folder (helpers live in ``tests/support/``).

Every test folder is a package (``__init__.py``), so pytest imports the modules as
``tests.<package>.test_<topic>`` with the repository root on ``sys.path``: test files with the
same name in two folders do not clash, and helpers are imported as ``tests.support.<module>``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support.paths import ASSETS


@pytest.fixture
def assets() -> Path:
    if not ASSETS.is_dir():
        pytest.skip(f"third-party assets folder {ASSETS} is absent")
    return ASSETS

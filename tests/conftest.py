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


@pytest.fixture(scope="session")
def generic_model():
    """The shipped generic head (:func:`workbench.generic.model.load_model` of the default card), loaded once.

    Shared by every test that reads it: tests must not modify its arrays in place.
    """
    from workbench.generic.model import default_card_path, load_model

    return load_model(default_card_path())

"""Checks that a written picture carries its key (workbench.render.legend)."""

from __future__ import annotations

import numpy as np

from workbench.render.legend import PANEL_W, ColourScale, bar_strip


def assert_colour_bar(img: np.ndarray, scale: ColourScale, tol: int = 2) -> None:
    """The right :data:`PANEL_W` columns of ``img (h, w, 3)`` hold ``scale``'s colour bar: every
    row of the strip has the colour map's colour of its value (top = vmax), within ``tol`` levels."""
    panel = img[:, -PANEL_W:].astype(int)
    x0, x1, y0, y1 = bar_strip(img.shape[0])
    strip = panel[y0:y1, x0:x1]
    assert (strip.max(axis=1) - strip.min(axis=1)).max() <= tol, "colour bar rows are not uniform"
    values = scale.vmin + np.linspace(1.0, 0.0, y1 - y0) * (scale.vmax - scale.vmin)
    expected = scale.colours(values).astype(int)
    assert np.abs(strip[:, (x1 - x0) // 2] - expected).max() <= tol, "colour bar does not match the colour map"


def assert_legend_swatches(img: np.ndarray, colours: list[tuple[int, int, int]]) -> None:
    """The right :data:`PANEL_W` columns of ``img`` show a swatch of every colour in ``colours``."""
    panel = img[:, -PANEL_W:].reshape(-1, 3)
    present = {tuple(c) for c in np.unique(panel, axis=0)}
    missing = [c for c in colours if tuple(int(x) for x in c) not in present]
    assert not missing, f"legend lacks swatches {missing}"

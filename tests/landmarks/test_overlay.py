"""Landmark overlays draw marks, reprojections and residuals, and carry their legend."""

import numpy as np

from tests.support.pictures import assert_legend_swatches
from workbench.landmarks.overlay import GREEN, MAGENTA, RED, YELLOW, draw_residuals
from workbench.render.legend import PANEL_W


def test_overlay_draws_every_kind_and_names_each_colour():
    img = np.zeros((200, 300, 3), np.uint8)
    obs = np.array([[50.0, 50.0], [150.0, 100.0], [250.0, 150.0]])
    rep = obs + [[1.0, 0.5], [0.5, -1.0], [np.nan, np.nan]]
    out = draw_residuals(img, obs, rep, np.array([True, False, True]), magnify=20)
    assert out.shape == (200, 300 + PANEL_W, 3) and not img.any()  # the input is not modified
    px = out[:, :300].reshape(-1, 3).astype(int)
    for c in (GREEN, RED, YELLOW, MAGENTA):  # lines are antialiased: some pixel close to each colour
        assert np.abs(px - c).max(axis=1).min() <= 60, c
    assert_legend_swatches(out, [GREEN, RED, YELLOW, MAGENTA])

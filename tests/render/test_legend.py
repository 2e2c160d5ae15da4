"""The picture keys: colour bars that match their colour map, legends, titles, scale bars."""

import numpy as np
import pytest

from tests.support.pictures import assert_colour_bar, assert_legend_swatches
from workbench.render.legend import PANEL_W, TITLE_H, ColourScale, data_scale, legend, scale_bar, ticks, titled, with_key


def test_colour_bar_matches_its_colour_map_and_fails_on_another():
    img = np.full((300, 200, 3), 255, np.uint8)
    scale = ColourScale("surface error", 2.5, unit="mm")
    out = with_key(img, scale)
    assert out.shape == (300, 200 + PANEL_W, 3) and (out[:, :200] == 255).all()
    assert_colour_bar(out, scale)
    with pytest.raises(AssertionError):
        assert_colour_bar(out, ColourScale("surface error", 2.5, unit="mm", cmap="viridis"))
    with pytest.raises(AssertionError):
        assert_colour_bar(img, scale)  # no key at all


def test_data_scale_tops_at_the_percentile_rounded_up():
    v = np.r_[np.linspace(0.0, 1.234, 1000), np.nan]
    s = data_scale(v, "x", "mm")
    assert s.vmax == pytest.approx(1.3) and s.vmin == 0 and "99th percentile" in s.note
    assert (s.colours(np.array([np.nan])) == 128).all()
    assert data_scale(np.zeros(5), "x", "mm").vmax == 1.0  # an all-zero map still has a readable scale


def test_legend_shows_every_swatch_and_title_strip_adds_height():
    entries = [("left", (230, 25, 75)), ("center", (60, 180, 75)), ("none", (0, 0, 0))]
    out = with_key(np.zeros((200, 100, 3), np.uint8), legend(entries, 200, "source view"))
    assert_legend_swatches(out, [c for _, c in entries])
    with pytest.raises(AssertionError):
        assert_legend_swatches(out, [(1, 2, 3)])
    t = titled(np.zeros((50, 300, 3), np.uint8), "front")
    assert t.shape == (50 + TITLE_H, 300, 3) and t[:TITLE_H].max() > 200  # text drawn in the strip


def test_ticks_are_round_and_inside_the_range():
    assert ticks(0.0, 3.5).tolist() == [0.0, 1.0, 2.0, 3.0]
    assert ticks(0.0, 1.0).tolist() == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    assert ticks(0.0, 0.99).tolist() == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])
    assert ticks(2.0, 2.0).tolist() == [2.0]


def test_scale_bar_length_matches_px_per_mm():
    img = np.full((200, 500, 3), 255, np.uint8)
    out = scale_bar(img, px_per_mm=2.0)  # a fifth of the width = 50 mm -> a 50 mm bar of 100 px
    row = out[200 - 16]
    dark = np.flatnonzero(row.sum(axis=1) < 300)
    assert dark.min() == 14 and dark.max() - dark.min() == 100

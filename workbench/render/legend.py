"""Keys for the pictures the workbench writes: colour bars, category legends, panel titles, scale bars.

Every picture that encodes a quantity by colour carries a colour bar with its label, unit and
how its range was chosen; every picture that encodes a category by colour (cameras, layers)
carries a legend; every panel of a composite has a title; geometry carries a scale bar in mm.
They are drawn here so that they look alike and so that a test can find them: a key panel is
:data:`PANEL_W` px wide and sits on the right of its picture, and a colour bar's strip occupies
:func:`bar_strip` of its panel (top = ``vmax``, bottom = ``vmin``).

Text is OpenCV's Hershey font (no font files, identical on every machine).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np

PANEL_W = 180
"""Width of a key panel (colour bar or legend), px."""

TITLE_H = 26
"""Height of a panel title strip, px."""

INK, PAPER, NO_DATA = (235, 235, 235), (24, 24, 24), (128, 128, 128)
"""Text colour, key-panel background, colour of a value that is not a number (RGB)."""

_FONT, _SCALE = cv2.FONT_HERSHEY_SIMPLEX, 0.45


@dataclass(frozen=True)
class ColourScale:
    """A colour map over ``[vmin, vmax]`` and what it means.

    ``label`` names the quantity, ``unit`` its unit ("" for none), ``note`` how the range was
    chosen (e.g. "top: 99th percentile"); ``cmap`` is a matplotlib colour-map name.
    """

    label: str
    vmax: float
    vmin: float = 0.0
    unit: str = ""
    cmap: str = "inferno"
    note: str = ""

    def colours(self, values: np.ndarray) -> np.ndarray:
        """(n, 3) uint8 colours of ``values (n,)``, clipped to the range; NaN -> :data:`NO_DATA`."""
        from matplotlib import colormaps  # matplotlib (about a second to import) only where colour is mapped

        v = np.asarray(values, dtype=np.float64)
        span = self.vmax - self.vmin
        x = np.clip((np.nan_to_num(v, nan=self.vmin) - self.vmin) / (span if span > 0 else 1.0), 0.0, 1.0)
        rgb = np.round(colormaps[self.cmap](x)[..., :3] * 255).astype(np.uint8)
        rgb[~np.isfinite(v)] = NO_DATA
        return rgb


def data_scale(values: np.ndarray, label: str, unit: str, q: float = 99.0, cmap: str = "inferno") -> ColourScale:
    """A scale from 0 to the ``q``-th percentile of the finite ``values`` (rounded up to 2
    significant digits, so ticks read well), stated in the scale's note. The percentile, not
    the maximum: one outlier would otherwise paint everything else in the bottom colour."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    top = float(np.percentile(v, q)) if v.size else 1.0
    top = _round_up(top) if top > 0 else 1.0
    return ColourScale(label, top, 0.0, unit, cmap, f"top: {q:g}th percentile")


def _round_up(x: float) -> float:
    """``x > 0`` rounded up to two significant digits."""
    e = 10.0 ** (np.floor(np.log10(x)) - 1)
    return float(np.ceil(x / e - 1e-9) * e)


def bar_strip(height: int) -> tuple[int, int, int, int]:
    """``(x0, x1, y0, y1)`` of the colour strip in a colour-bar panel of ``height`` px (half-open)."""
    return 12, 34, 56, max(57, height - 40)


def ticks(vmin: float, vmax: float, most: int = 6) -> np.ndarray:
    """Round tick values in ``[vmin, vmax]``: multiples of the smallest step of 1, 2, 2.5 or 5
    times a power of ten that gives at most ``most`` ticks."""
    span = vmax - vmin
    if not span > 0:
        return np.array([vmin])
    base = 10.0 ** np.floor(np.log10(span / most))
    step = next(m * base for m in (1, 2, 2.5, 5, 10) if span / (m * base) <= most - 1 + 1e-9)
    return np.arange(np.ceil(vmin / step - 1e-9), np.floor(vmax / step + 1e-9) + 1) * step


def _text(img: np.ndarray, text: str, org: tuple[int, int], scale: float = _SCALE) -> None:
    cv2.putText(img, text, org, _FONT, scale, INK, 1, cv2.LINE_AA)


def _wrapped(text: str, width_px: int, scale: float = _SCALE) -> list[str]:
    """``text`` broken at spaces into lines that fit ``width_px``."""
    lines: list[str] = []
    for word in text.split():
        trial = f"{lines[-1]} {word}" if lines else word
        if lines and cv2.getTextSize(trial, _FONT, scale, 1)[0][0] <= width_px:
            lines[-1] = trial
        else:
            lines.append(word)
    return lines


def colour_bar(scale: ColourScale, height: int) -> np.ndarray:
    """(height, PANEL_W, 3) uint8: the scale's strip with 5 ticks, its label and unit on top and
    its note below."""
    panel = np.empty((height, PANEL_W, 3), np.uint8)
    panel[:] = PAPER
    x0, x1, y0, y1 = bar_strip(height)
    t = np.linspace(1.0, 0.0, y1 - y0)  # top row = vmax
    panel[y0:y1, x0:x1] = scale.colours(scale.vmin + t * (scale.vmax - scale.vmin))[:, None, :]
    title = f"{scale.label} ({scale.unit})" if scale.unit else scale.label
    for k, line in enumerate(_wrapped(title, PANEL_W - 12)[:2]):
        _text(panel, line, (8, 18 + 18 * k))
    span = scale.vmax - scale.vmin
    for v in ticks(scale.vmin, scale.vmax):
        y = int(round(y1 - 1 - (v - scale.vmin) / (span if span > 0 else 1.0) * (y1 - 1 - y0)))
        panel[y, x1:x1 + 5] = INK
        _text(panel, f"{v:.4g}", (x1 + 9, y + 5))
    for k, line in enumerate(_wrapped(scale.note, PANEL_W - 12)[:2]):
        _text(panel, line, (8, y1 + 18 + 16 * k), 0.4)
    return panel


def legend(entries: Sequence[tuple[str, tuple[int, int, int]]], height: int, title: str = "") -> np.ndarray:
    """(height, PANEL_W, 3) uint8: a swatch and a name for every ``(name, rgb uint8)``."""
    panel = np.empty((height, PANEL_W, 3), np.uint8)
    panel[:] = PAPER
    y = 10
    if title:
        _text(panel, title, (8, y + 12))
        y += 26
    for name, rgb in entries:
        if y + 18 > height:
            break
        panel[y:y + 16, 10:26] = np.asarray(rgb, np.uint8)
        panel[y:y + 16, 10:26][[0, -1]] = INK
        _text(panel, str(name)[:18], (34, y + 13))
        y += 24
    return panel


def with_key(img: np.ndarray, key: np.ndarray | ColourScale) -> np.ndarray:
    """``img (h, w, 3) uint8`` with a key panel (a :func:`colour_bar` of a scale, or a panel) on its right."""
    h = img.shape[0]
    panel = colour_bar(key, h) if isinstance(key, ColourScale) else key
    if panel.shape[0] != h:
        raise ValueError(f"key panel is {panel.shape[0]} px high, the picture {h}")
    return np.hstack([img, panel])


def titled(img: np.ndarray, title: str) -> np.ndarray:
    """``img (h, w, 3) uint8`` with a :data:`TITLE_H` px strip above it naming the panel."""
    strip = np.empty((TITLE_H, img.shape[1], 3), np.uint8)
    strip[:] = PAPER
    _text(strip, title, (8, TITLE_H - 8), 0.5)
    return np.vstack([strip, img])


def scale_bar(img: np.ndarray, px_per_mm: float, colour: tuple[int, int, int] = (40, 40, 40),
              note: str = "") -> np.ndarray:
    """A copy of ``img`` with a bar of a round length in mm (about a fifth of the width) at its
    bottom left; ``px_per_mm`` holds at the depth the bar describes (``note`` says which)."""
    out = img.copy()
    h, w = out.shape[:2]
    mm = w / 5.0 / px_per_mm
    length = max(c for c in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000) if c <= max(mm, 1))
    n = int(round(length * px_per_mm))
    x0, y = 14, h - 16
    cv2.rectangle(out, (x0, y - 3), (x0 + n, y + 3), colour, -1)
    cv2.putText(out, f"{length} mm{' ' + note if note else ''}", (x0, y - 10), _FONT, _SCALE, colour, 1, cv2.LINE_AA)
    return out

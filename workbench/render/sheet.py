"""Contact sheets: many images in one labelled grid, for previews and reports."""

from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np

from workbench.io.images import as_uint8


def contact_sheet(
    images: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    *,
    cols: int | None = None,
    tile: int = 320,
    background: tuple[int, int, int] = (24, 24, 24),
) -> np.ndarray:
    """Tile images into a labelled grid.

    Parameters
    ----------
    images : RGB uint8 (H, W, 3), grey uint8 (H, W) or bool masks; each is scaled to fit a
        ``tile`` x ``tile`` cell (aspect kept, area-averaged when shrinking).
    labels : one caption per image (drawn under it), or None.
    cols : number of columns (default: ceil(sqrt(n))).

    Returns
    -------
    (rows * (tile + label strip), cols * tile, 3) uint8 RGB.
    """
    n = len(images)
    if n == 0:
        raise ValueError("contact_sheet needs at least one image")
    if labels is not None and len(labels) != n:
        raise ValueError(f"{n} images but {len(labels)} labels")
    cols = int(cols or int(np.ceil(np.sqrt(n))))
    rows = int(np.ceil(n / cols))
    strip = 24 if labels is not None else 0
    sheet = np.empty((rows * (tile + strip), cols * tile, 3), dtype=np.uint8)
    sheet[:] = background
    for k, img in enumerate(images):
        r, c = divmod(k, cols)
        cell = _fit(_as_rgb(img), tile)
        y0 = r * (tile + strip) + (tile - cell.shape[0]) // 2
        x0 = c * tile + (tile - cell.shape[1]) // 2
        sheet[y0 : y0 + cell.shape[0], x0 : x0 + cell.shape[1]] = cell
        if labels is not None:
            org = (c * tile + 6, r * (tile + strip) + tile + strip - 7)
            cv2.putText(sheet, str(labels[k])[:40], org, cv2.FONT_HERSHEY_SIMPLEX, 0.5, (235, 235, 235), 1, cv2.LINE_AA)
    return sheet


def _as_rgb(img: np.ndarray) -> np.ndarray:
    a = as_uint8(img, "contact_sheet")
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    return a[:, :, :3]


def _fit(img: np.ndarray, tile: int) -> np.ndarray:
    h, w = img.shape[:2]
    scale = tile / max(h, w)
    size = (max(1, int(round(w * scale))), max(1, int(round(h * scale))))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    return cv2.resize(img, size, interpolation=interp)

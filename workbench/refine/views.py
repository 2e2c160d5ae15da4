"""The calibrated views the refinement matches in: grey image pyramids, optional head masks, bilinear lookup.

Matching compares intensities, not colours: each RGB image becomes one grey channel (Rec. 601
luma, float32 in [0, 1]), and a Gaussian pyramid (OpenCV ``pyrDown``: 5-tap blur, every second
row and column) serves the coarse-to-fine search. ``pyrDown`` keeps pixel ``2j`` of a level as
pixel ``j`` of the next, so with the project's pixel convention ((0, 0) = the centre of the top-left
pixel) a position ``uv`` at full resolution is ``uv / 2**level`` at ``level``.

Lookups are bilinear in float32 with the clamp-to-edge rule, one gather per array of positions
(no per-point Python loop); OpenCV's ``remap`` is not used because it rounds its interpolation
weights to 1/32 px, which is of the order of the sub-pixel shifts the search resolves.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.core.errors import FieldError

LUMA = np.array([0.299, 0.587, 0.114], dtype=np.float32)
"""Rec. 601 weights of R, G, B in the grey image."""

MIN_IMAGE_STD = 1e-4
"""Grey standard deviation (0..1 scale) below which a whole image counts as having no texture."""


@dataclass(frozen=True, eq=False)
class Views:
    """The capture views of one refinement.

    Attributes
    ----------
    cameras : the calibrated cameras (K, distortion, R, t), at least 2.
    pyramids : per camera, its grey pyramid: level 0 is the (H, W) float32 image in [0, 1],
        level k is (about) (H / 2**k, W / 2**k).
    masks : per camera an (H, W) bool head mask (True = head) or None (no mask: every pixel may match).
    """

    cameras: tuple[Camera, ...]
    pyramids: tuple[tuple[np.ndarray, ...], ...]
    masks: tuple[np.ndarray | None, ...]

    @property
    def levels(self) -> int:
        """Number of pyramid levels (the same for every view)."""
        return len(self.pyramids[0])

    def sample(self, c: int, level: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear grey values (float32) of camera ``c``'s image at ``level``, at positions ``(x, y)`` of that level."""
        return bilinear(self.pyramids[c][level], x, y)


def grey(image: np.ndarray) -> np.ndarray:
    """(H, W) float32 grey image in [0, 1] from an (H, W, 3) RGB or (H, W) image (uint8 or float in [0, 1])."""
    a = np.asarray(image)
    scale = np.float32(1.0 / 255.0) if a.dtype == np.uint8 else np.float32(1.0)
    a = a.astype(np.float32) * scale
    if a.ndim == 3:
        a = a[..., :3] @ LUMA
    if a.ndim != 2:
        raise ValueError(f"expected an (H, W) or (H, W, 3) image, got shape {np.shape(image)}")
    return np.ascontiguousarray(a)


def pyramid(image: np.ndarray, levels: int) -> tuple[np.ndarray, ...]:
    """Gaussian pyramid of a grey float32 image: ``levels`` arrays, the first the image itself."""
    out = [np.ascontiguousarray(image, dtype=np.float32)]
    for _ in range(1, int(levels)):
        out.append(cv2.pyrDown(out[-1]))
    return tuple(out)


def make_views(cameras: list[Camera], images: list[np.ndarray], masks: list[np.ndarray | None] | None = None,
               levels: int = 3) -> Views:
    """Check the views and build their grey pyramids.

    Parameters
    ----------
    cameras : calibrated cameras (at least 2: a photometric match needs two views of a point).
    images : per camera its (H, W, 3) RGB or (H, W) grey image (uint8, or float in [0, 1]) of the
        camera's size.
    masks : per camera an (H, W) bool head mask or None; None for no masks at all.
    levels : pyramid levels (1 = full resolution only).

    Raises
    ------
    FieldError
        ``cameras`` when fewer than 2 are given or the counts differ; ``images[k]`` when an image
        has the wrong size or no texture at all (constant); ``masks[k]`` for a mask of the wrong size.
    """
    if len(cameras) < 2:
        raise FieldError("cameras", f"dense refinement matches a point between views and needs at least 2 calibrated cameras, got {len(cameras)}")
    masks = [None] * len(cameras) if masks is None else list(masks)
    if len(images) != len(cameras) or len(masks) != len(cameras):
        raise FieldError("cameras", f"{len(cameras)} cameras but {len(images)} images and {len(masks)} masks")
    pyrs, ms = [], []
    for k, (cam, img, m) in enumerate(zip(cameras, images, masks)):
        g = grey(img)
        if g.shape != (cam.height, cam.width):
            raise FieldError(f"images[{k}]", f"camera {cam.name} is {cam.width}x{cam.height} px, its image {g.shape[1]}x{g.shape[0]}")
        if float(g.std()) < MIN_IMAGE_STD:
            raise FieldError(f"images[{k}]", f"the image of camera {cam.name} is constant (no texture to match)")
        if m is not None:
            m = np.asarray(m, dtype=bool)
            if m.shape != g.shape:
                raise FieldError(f"masks[{k}]", f"camera {cam.name}'s mask has shape {m.shape}, its image {g.shape}")
        pyrs.append(pyramid(g, levels))
        ms.append(m)
    return Views(tuple(cameras), tuple(pyrs), tuple(ms))


def bilinear(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear lookup of a 2D float32 ``image`` at pixel positions ``(x, y)`` (any equal shapes).

    Positions are clamped to the pixel centres of the border (clamp-to-edge; NaN counts as the
    top-left border); the result has the shape of ``x``, float32.
    """
    h, w = image.shape
    x = np.fmin(np.fmax(np.asarray(x, dtype=np.float32), np.float32(0.0)), np.float32(w - 1))
    y = np.fmin(np.fmax(np.asarray(y, dtype=np.float32), np.float32(0.0)), np.float32(h - 1))
    x0 = np.minimum(x.astype(np.int32), w - 2)
    y0 = np.minimum(y.astype(np.int32), h - 2)
    fx = x - x0
    fy = y - y0
    flat = image.reshape(-1)
    i00 = y0 * w + x0
    top = flat[i00]
    top += (flat[i00 + 1] - top) * fx
    bot = flat[i00 + w]
    bot += (flat[i00 + w + 1] - bot) * fx
    bot -= top
    bot *= fy
    bot += top
    return bot


def in_mask(mask: np.ndarray | None, uv: np.ndarray) -> np.ndarray:
    """(N,) bool: the nearest pixel of ``uv`` (N, 2) lies in ``mask`` (all True without a mask;
    positions outside the image or NaN are outside)."""
    if mask is None:
        return np.all(np.isfinite(uv), axis=1)
    H, W = mask.shape
    with np.errstate(invalid="ignore"):
        c, r = np.rint(uv[:, 0]), np.rint(uv[:, 1])
        ok = (c >= 0) & (c < W) & (r >= 0) & (r < H)
    out = np.zeros(len(uv), dtype=bool)
    out[ok] = mask[r[ok].astype(np.int64), c[ok].astype(np.int64)]
    return out

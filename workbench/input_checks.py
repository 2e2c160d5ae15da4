"""Checks of the rig's capture files before any stage works: every camera's image, mask and landmarks.

A run checks, when it starts and whatever stage reads them later (also a held-out camera's,
and files this pipeline's stages never read: the rig is one input), every camera's

- image: a PNG or JPEG whose header gives the camera's size (EXIF may turn a JPEG: either way
  round), 8 bits per sample, complete (PNG: its IEND chunk; JPEG: its end marker), and in
  colour when the run makes a colour texture from it (``colour``: capture cameras only);
- mask: decodable at the camera's size, 8-bit, binary (only 0 and 255: a mask with other values
  is a greyscale picture or a 0/1 export, whose threshold would be a guess), neither empty nor
  full (a head mask separates the head from the background; an all-white mask would pass the
  silhouette fit and the texture's leakage figure while measuring nothing);
- landmarks, when the camera has a mask: every point of its landmark file lies on the head,
  within :func:`head_margin_px` of the mask (see :func:`check_landmarks_on_head` for who is blamed).

Cheap on purpose: images by their headers and last bytes, each mask decoded once. Every failure
is one :class:`~workbench.errors.InputError` naming the file and the rig field
(``cameras[i].image``, ``cameras[i].mask``) or the landmark.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from workbench.errors import InputError
from workbench.io.images import read_header, read_stored
from workbench.landmarks.io import read_landmarks
from workbench.rig.rigfile import Rig


def check_rig_files(rig: Rig, colour: bool = False) -> None:
    """Check every camera's image, mask and landmarks (module notes); ``colour``: the run makes a
    colour texture from the capture images, so they must be in colour."""
    for i, e in enumerate(rig.doc.cameras):
        size = (e.width, e.height)
        if e.image is not None:
            check_image(rig.resolve(e.image), size, f"cameras[{i}].image", colour and e.role == "capture")
        mask = check_mask(rig.resolve(e.mask), size, f"cameras[{i}].mask") if e.mask is not None else None
        if mask is not None and e.landmarks is not None:
            check_landmarks_on_head(read_landmarks(rig.resolve(e.landmarks), e.width, e.height), mask,
                                    rig.resolve(e.landmarks), rig.resolve(e.mask), f"cameras[{i}].mask")


def check_image(path: Path, size: tuple[int, int], field: str, colour: bool = False) -> None:
    """A capture image by its header: PNG or JPEG, ``size`` (width, height), 8-bit, complete, colour if asked."""
    h = read_header(path)
    if h is None:  # neither PNG nor JPEG: decoded (rare), the same rules on the pixels
        img = read_stored(path, size, field)
        if img.dtype != np.uint8:
            raise InputError(path, field, f"a {img.dtype.itemsize * 8}-bit image; the workbench reads 8-bit images (convert it to 8 bits per channel)")
        if colour and img.ndim == 2:
            raise InputError(path, field, "a greyscale image, but the texture stage needs colour captures (give the colour image)")
        return
    fits = {tuple(size)} if h.format == "PNG" else {tuple(size), tuple(size)[::-1]}
    if (h.width, h.height) not in fits:
        raise InputError(path, field, f"image is {h.width}x{h.height}, the rig says {size[0]}x{size[1]} (from the file's header)")
    if h.bit_depth != 8:
        raise InputError(path, field, f"a {h.bit_depth}-bit {h.format}; the workbench reads 8-bit images (convert it to 8 bits per channel)")
    if not h.complete:
        raise InputError(path, field, f"the {h.format} file is cut short (no end marker): truncated or still being written")
    if colour and not h.colour:
        raise InputError(path, field, "a greyscale image, but the texture stage needs colour captures (give the colour image)")


def check_mask(path: Path, size: tuple[int, int], field: str) -> np.ndarray:
    """Decode a head mask once and check it (module notes); returns it as bool (H, W), True = head."""
    h = read_header(path)
    if h is not None and h.bit_depth != 8:
        raise InputError(path, field, f"a {h.bit_depth}-bit mask; expected an 8-bit mask of 0 (background) and 255 (head)")
    img = read_stored(path, size, field)
    if img.dtype != np.uint8:
        raise InputError(path, field, f"a {img.dtype.itemsize * 8}-bit mask; expected an 8-bit mask of 0 (background) and 255 (head)")
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    counts = np.bincount(img.ravel(), minlength=256)
    values = np.flatnonzero(counts)
    if not set(values.tolist()) <= {0, 255}:
        raise InputError(path, field, f"mask values are {_value_set(values)}, expected 0 and 255 (background and head)")
    if counts[255] == 0:
        raise InputError(path, field, "the head mask is empty (every pixel 0): it must be 255 on the head")
    if counts[0] == 0:
        raise InputError(path, field, "the head mask is full (every pixel 255): it must be 0 off the head")
    return img == 255


def head_margin_px(size: tuple[int, int]) -> float:
    """How far (px) a landmark may lie outside its view's head mask: 1 % of the image's larger side,
    at least 3 px. The outline points (jaw, ears) lie on the silhouette, where a hand-marked or
    detected point and the mask's edge disagree by a few pixels; a point farther out belongs to
    another view or another head."""
    return max(3.0, 0.01 * max(size))


def check_landmarks_on_head(points: dict[str, np.ndarray], mask: np.ndarray, landmarks_path: Path, mask_path: Path,
                            mask_field: str) -> None:
    """Every landmark within :func:`head_margin_px` of the head mask (bool (H, W), True = head).

    When most of the view's points are off the mask, the mask is blamed (it is not this view's
    head: another camera's, shifted, inverted); when a few are, the farthest of them is (a point
    marked in the background).
    """
    if not points:
        return
    H, W = mask.shape
    names = list(points)
    xy = np.array([points[n] for n in names])
    ij = np.clip(np.rint(xy).astype(int), 0, [W - 1, H - 1])
    if mask[ij[:, 1], ij[:, 0]].all():
        return
    dist = cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[ij[:, 1], ij[:, 0]]
    off = np.flatnonzero(dist > head_margin_px((W, H)))
    if off.size == 0:
        return
    k = int(off[np.argmax(dist[off])])  # the farthest: the clearest example
    where = f"'{names[k]}' at [{xy[k, 0]:.1f}, {xy[k, 1]:.1f}], {dist[k]:.0f} px from it"
    if 2 * off.size > len(names):
        raise InputError(mask_path, mask_field, f"{off.size} of the {len(names)} landmarks of {landmarks_path} lie off this head "
                                                f"mask (e.g. {where}): the mask is not of this view's head")
    raise InputError(landmarks_path, names[k], f"point [{xy[k, 0]:.1f}, {xy[k, 1]:.1f}] lies {dist[k]:.0f} px outside the head "
                                               f"mask {mask_path} ({mask_field}); it must be on the head")


def _value_set(values: np.ndarray) -> str:
    """``{0, 1}``; past six values ``{0, 3, 17, ..., 255} (40 values)``."""
    v = values.tolist()
    if len(v) <= 6:
        return "{" + ", ".join(map(str, v)) + "}"
    return "{" + ", ".join(map(str, v[:3])) + ", ..., " + str(v[-1]) + "}" + f" ({len(v)} values)"

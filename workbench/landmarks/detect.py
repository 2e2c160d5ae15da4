"""Automatic 2D landmark detection in one view, mapped to the workbench's landmark scheme.

The paper marks feature points by hand; this module finds them with a pre-trained detector
that runs offline on a model shipped inside a PyPI package (the ``detect`` extra). One backend
today, ``dlib`` (:mod:`workbench.landmarks.detect_dlib`): its 68 points are the iBUG-68
annotation in iBUG order, which is exactly the scheme's ``"0".."67"`` (point 0 on the subject's
right), so the mapping is the identity. Checked on rendered ICT-FaceKit heads against the
ICT-FaceKit README's iBUG vertex list (tests/landmarks/test_detect.py).

Not given by the backend, hence never produced: the ear points ``ear_{r,l}_*`` (no packaged
detector we can install beside headless OpenCV marks ears) and dense correspondences (dlib has
none beyond the 68). :attr:`Detection.dense` is the slot for a backend that has them: an (M, 2)
array in the backend's own fixed order, NaN = not found. No backend fills it today, so nothing
downstream reads it yet; the intended file is ``dense.json`` in the landmarks stage folder,
``{"backend": str, "views": {camera: [[x, y] | null, ...]}}`` (MediaPipe's 468/478-point mesh,
measured as the peer in benchmarks/bench_detect.py, would be the candidate).

Jaw-contour caveat: iBUG's points 0-16 follow the visible outline of the cheek and chin, so in a
view turned away from one side they slide along the silhouette instead of staying on the same
skin point; the multi-view check (:mod:`workbench.landmarks.consistency`) is what catches that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.landmarks.scheme import IBUG68

BACKENDS = ("dlib",)


class DetectorUnavailable(ImportError):
    """The backend's packages are not installed (the ``detect`` extra)."""


@dataclass(frozen=True)
class Detection:
    """One face found in one image.

    Attributes
    ----------
    points : (68, 2) float64 iBUG-68 pixel positions ((0, 0) = centre of the top-left pixel).
    score : detector confidence (backend units; dlib: HOG-SVM margin, > 0 is a face).
    box : (left, top, right, bottom) face box, px.
    backend : name of the backend that produced it.
    dense : optional (M, 2) extra correspondences in the backend's fixed order.
    """

    points: np.ndarray
    score: float
    box: tuple[float, float, float, float]
    backend: str
    dense: np.ndarray | None = None


def detect(image: np.ndarray, backend: str = "dlib", detect_px: int = 640) -> Detection | None:
    """Find the subject's face and its 68 points; None when no face is found.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB.
    backend : one of :data:`BACKENDS`.
    detect_px : longest side (px) of the down-scaled copy the face box is searched in.

    Raises
    ------
    DetectorUnavailable
        The backend's packages are not installed.
    """
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {img.dtype} {img.shape}")
    if backend == "dlib":
        # The backend module imports this one's Detection types (a module-level import would be circular).
        from workbench.landmarks import detect_dlib

        return detect_dlib.detect(img, detect_px=detect_px)
    raise ValueError(f"unknown landmark detector backend {backend!r} (expected one of {BACKENDS})")


def to_scheme(det: Detection | None, width: int | None = None, height: int | None = None) -> dict[str, tuple[float, float]]:
    """Map a detection to scheme names ``{name: (x, y)}``; points outside the image are dropped.

    iBUG-68 index ``i`` is the scheme name ``str(i)`` (identity mapping, see the module docstring).
    """
    if det is None:
        return {}
    out = {}
    for name, (x, y) in zip(IBUG68, det.points):
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        if width is not None and height is not None and not (-0.5 <= x <= width - 0.5 and -0.5 <= y <= height - 0.5):
            continue
        out[name] = (float(x), float(y))
    return out


def detect_landmarks(image: np.ndarray, backend: str = "dlib") -> dict[str, tuple[float, float]]:
    """Landmarks of the subject's face in one RGB uint8 image: ``{name: (x, y)}`` px ({} if no face)."""
    img = np.asarray(image)
    return to_scheme(detect(img, backend), img.shape[1], img.shape[0])


def available(backend: str = "dlib") -> bool:
    """The backend's packages import (the ``detect`` extra is installed)."""
    try:
        if backend == "dlib":
            from workbench.landmarks import detect_dlib  # as in detect(): circular at module level

            detect_dlib._models()
            return True
    except DetectorUnavailable:
        return False
    return False

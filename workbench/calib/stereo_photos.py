"""The OpenCV stereo chessboard sample photos as calibration input (real photographs).

``left01..14.jpg`` / ``right01..14.jpg`` (no 10) of a 9x6-inner-corner chessboard; the square
size is unknown upstream, so object points are in units of squares (``square_mm = 1``).
Used by the tests and the benchmark to hold our calibration against ``cv2.stereoCalibrate``
on the same detections.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from workbench.calib.observations import Observations
from workbench.calib.targets import board_corners, detect_chessboard
from workbench.core.camera import Camera

SQUARES = (10, 7)  # 9 x 6 inner corners


def load_observations(folder: Path) -> tuple[list[Camera], Observations, int]:
    """Detect the chessboard in every pair; returns camera templates, observations, pair count.

    Only pairs detected in both images are kept (frame k = k-th such pair).
    """
    folder = Path(folder)
    X = board_corners(SQUARES, 1.0)
    parts, k, size = [], 0, None
    for left in sorted(folder.glob("left*.jpg")):
        right = folder / left.name.replace("left", "right")
        g1, g2 = cv2.imread(str(left), cv2.IMREAD_GRAYSCALE), cv2.imread(str(right), cv2.IMREAD_GRAYSCALE)
        if g1 is None or g2 is None:
            continue
        d1, d2 = detect_chessboard(g1, SQUARES), detect_chessboard(g2, SQUARES)
        if len(d1) != len(X) or len(d2) != len(X):
            continue
        size = (g1.shape[1], g1.shape[0])
        parts += [Observations.of(0, k, d1.ids, X[d1.ids], d1.uv), Observations.of(1, k, d2.ids, X[d2.ids], d2.uv)]
        k += 1
    w, h = size
    tmpl = [Camera(n, w, h, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4), "OPENCV") for n in ("left", "right")]
    return tmpl, Observations.concat(parts), k

"""Real photos (OpenCV's stereo chessboard sample, ../shared/assets): triangulate detected corners.

The rig is calibrated with OpenCV (calibrateCamera + stereoCalibrate, square = 25 mm by
choice); our triangulation of every pair's 54 corners must reproduce the board's geometry and
agree with pycolmap's bundle adjustment of the same real, distorted observations.
"""

import numpy as np
import pytest
from tests.support.paths import asset

import cv2  # noqa: E402  (a core dependency: never skipped)

from workbench.core.camera import Camera  # noqa: E402
from workbench.reconstruct.colmap import build_reconstruction, colmap_bundle_adjust, colmap_triangulate, points_of  # noqa: E402
from workbench.reconstruct.triangulate import triangulate  # noqa: E402

SQUARE = 25.0
PAIRS = (1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14)


@pytest.fixture(scope="module")
def stereo():
    folder = asset("opencv_stereo")
    objp = np.zeros((54, 3), np.float32)
    objp[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * SQUARE
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    left, right = [], []
    for i in PAIRS:
        for side, out in (("left", left), ("right", right)):
            g = cv2.imread(str(folder / f"{side}{i:02d}.jpg"), cv2.IMREAD_GRAYSCALE)
            ok, c = cv2.findChessboardCorners(g, (9, 6))
            assert ok, f"{side}{i:02d}"
            out.append(cv2.cornerSubPix(g, c, (11, 11), (-1, -1), crit))
    size = g.shape[::-1]
    flags = cv2.CALIB_FIX_K3
    O = [objp] * len(PAIRS)
    _, K1, d1, _, _ = cv2.calibrateCamera(O, left, size, None, None, flags=flags)
    _, K2, d2, _, _ = cv2.calibrateCamera(O, right, size, None, None, flags=flags)
    _, K1, d1, K2, d2, R, T, _, _ = cv2.stereoCalibrate(O, left, right, K1, d1, K2, d2, size,
                                                        flags=cv2.CALIB_FIX_INTRINSIC | flags)
    cams = [Camera("left", *size, K1, np.eye(3), np.zeros(3), d1.ravel()[:4], "OPENCV"),
            Camera("right", *size, K2, R, T.ravel(), d2.ravel()[:4], "OPENCV")]
    obs = np.stack([np.concatenate([c.reshape(-1, 2) for c in left]), np.concatenate([c.reshape(-1, 2) for c in right])])
    return cams, obs.astype(np.float64)


def test_board_geometry_is_reproduced(stereo):
    cams, obs = stereo
    tri = triangulate(cams, obs)
    assert tri.valid.all() and tri.reproj_rms_px() < 0.5
    boards = tri.X.reshape(len(PAIRS), 6, 9, 3)
    spacing = np.concatenate([np.linalg.norm(np.diff(boards, axis=2), axis=3).ravel(),
                              np.linalg.norm(np.diff(boards, axis=1), axis=3).ravel()])
    assert abs(np.median(spacing) / SQUARE - 1) < 0.01
    # the boards are flat: their out-of-plane scatter is triangulation noise, and the predicted
    # covariance along each board normal accounts for it (aggregate over the 13 boards)
    measured, predicted = [], []
    for b, cov in zip(boards.reshape(len(PAIRS), 54, 3), tri.cov.reshape(len(PAIRS), 54, 3, 3)):
        c = b - b.mean(axis=0)
        n = np.linalg.svd(c)[2][2]
        measured.append(np.sum((c @ n) ** 2) / (54 - 3))
        predicted.append(np.mean(np.einsum("i,nij,j->n", n, cov, n)))
    ratio = np.sqrt(np.mean(predicted) / np.mean(measured))
    assert 0.7 < ratio < 1.4, ratio


def test_agrees_with_opencv_and_pycolmap_on_real_observations(stereo):
    cams, obs = stereo
    tri = triangulate(cams, obs)
    # OpenCV's linear triangulation of the undistorted points: a different (algebraic) objective
    xn = [cv2.undistortPoints(o.reshape(-1, 1, 2), c.K, c.dist).reshape(-1, 2).T for c, o in zip(cams, obs)]
    P = [np.hstack([c.R, c.t[:, None]]) for c in cams]
    Xh = cv2.triangulatePoints(P[0], P[1], xn[0], xn[1])
    Xcv = (Xh[:3] / Xh[3]).T
    assert np.all(np.linalg.norm(Xcv - tri.X, axis=1) < 2 * tri.sigma_mm)  # differ well inside the noise
    # pycolmap BA of the same real distorted observations with the cameras fixed: same optimum
    rec, ids = build_reconstruction(cams, obs, tri.used, colmap_triangulate(cams, obs, tri.used))
    colmap_bundle_adjust(rec)
    assert np.linalg.norm(points_of(rec, ids) - tri.X, axis=1).max() < 1e-4

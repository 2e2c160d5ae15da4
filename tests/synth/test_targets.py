"""Planar board poses of the synthetic calibration captures: coverage, tilt, shared views, determinism."""

import cv2
import numpy as np
import pytest

from workbench.synth.cameras import rig_cameras
from workbench.synth.rig import PLANAR_BOARD
from workbench.synth.targets import board_poses

BOARD = PLANAR_BOARD
TARGET = np.array([0.0, 20.0, -10.0])


def _corners(R, t):
    W, H = BOARD.size_mm
    return np.array([[0, 0, 0], [W, 0, 0], [W, H, 0], [0, H, 0]], float) @ R.T + t


def _seen(cam, R, t, margin=0.0):
    """The camera sees the whole board, printed side."""
    X = _corners(R, t)
    uv, z = cam.project(X)
    facing = (R @ np.array([0.0, 0.0, -1.0])) @ (cam.center - X.mean(0)) > 0
    return bool(facing and np.all(z > 0) and np.all(cam.in_image(uv, margin)))


@pytest.fixture(scope="module")
def setup():
    cams, _ = rig_cameras(3, TARGET, np.random.default_rng([0, 1]))
    return cams, board_poses(BOARD, TARGET, cams, 24, np.random.default_rng([0, 2]))


def test_every_pose_seen_whole_by_one_camera_and_some_by_all(setup):
    cams, poses = setup
    assert len(poses) == 24
    seen = np.array([[_seen(c, R, t) for c in cams] for R, t in poses])
    assert seen.any(axis=1).all()
    assert seen.all(axis=1).sum() >= 6  # shared poses link the extrinsics
    assert (seen.sum(axis=0) >= 12).all()  # each camera sees a good number of whole boards


def test_boards_cover_every_image_corner(setup):
    cams, poses = setup
    for cam in cams:
        quads = [cam.project(_corners(R, t))[0].astype(np.float32) for R, t in poses if _seen(cam, R, t)]
        for fx, fy in ((0.08, 0.08), (0.92, 0.08), (0.08, 0.92), (0.92, 0.92)):
            p = (fx * cam.width, fy * cam.height)
            assert any(cv2.pointPolygonTest(q.reshape(-1, 1, 2), p, False) > 0 for q in quads), (cam.name, p)
        # and the board fills a good part of the frame in at least one view
        assert max(_area(q) for q in quads) > 0.25 * cam.width * cam.height


def test_strong_tilts_towards_the_cameras_that_see_them(setup):
    cams, poses = setup
    for cam in cams:
        tilts = []
        for R, t in poses:
            if _seen(cam, R, t):
                n = R @ np.array([0.0, 0.0, -1.0])
                v = cam.center - _corners(R, t).mean(0)
                tilts.append(np.degrees(np.arccos(n @ v / np.linalg.norm(v))))
        assert max(tilts) > 40 and min(tilts) < 30, cam.name


def test_poses_are_deterministic(setup):
    cams, poses = setup
    again = board_poses(BOARD, TARGET, cams, 24, np.random.default_rng([0, 2]))
    assert all(np.array_equal(R, R2) and np.array_equal(t, t2) for (R, t), (R2, t2) in zip(poses, again))


def _area(uv):
    x, y = uv[:, 0], uv[:, 1]
    return 0.5 * abs(x @ np.roll(y, 1) - y @ np.roll(x, 1))

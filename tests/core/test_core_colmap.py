"""core.colmap: a camera round-trips through pycolmap and projects like Camera.project (+0.5 px, once)."""

import numpy as np
import pytest

pycolmap = pytest.importorskip("pycolmap")

from workbench.core.camera import Camera  # noqa: E402
from workbench.core.colmap import (  # noqa: E402
    COLMAP_OFFSET,
    ImageKeypoints,
    colmap_camera,
    colmap_model,
    colmap_pose,
    read_model,
    to_colmap_pixels,
    write_model,
)


def _camera(model="OPENCV"):
    a = np.radians(20.0)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    dist = np.array([-0.12, 0.03, 0.001, -0.0007]) if model == "OPENCV" else np.zeros(0)
    K = np.array([[812.0, 0, 321.3], [0, 808.5, 239.7], [0, 0, 1]])
    return Camera("c", 640, 480, K, R, np.array([10.0, -5.0, 600.0]), dist, model)


def _points(n=40, seed=0):
    return np.random.default_rng(seed).uniform([-80, -80, -60], [80, 80, 60], size=(n, 3))


@pytest.mark.parametrize("model", ["PINHOLE", "OPENCV"])
def test_camera_projects_to_the_same_pixel_plus_half(model):
    cam = _camera(model)
    X = _points()
    uv, _ = cam.project(X)
    pc, pose = colmap_camera(cam, 1), colmap_pose(cam)
    assert pc.model_name == model
    Xc = np.array([pose * x for x in X])
    uv_colmap = np.asarray(pc.img_from_cam(Xc))[:, :2]
    assert np.abs(uv_colmap - COLMAP_OFFSET - uv).max() < 1e-9


@pytest.mark.parametrize("model", ["PINHOLE", "OPENCV"])
def test_model_round_trip_through_files(tmp_path, model):
    cams = [_camera(model), Camera("d", 640, 480, _camera(model).K, np.eye(3), np.array([0.0, 0, 650]), _camera(model).dist, model)]
    X = _points(12)
    images = []
    for i, cam in enumerate(cams):
        uv, _ = cam.project(X)
        images.append(ImageKeypoints(i, f"{cam.name}.png", uv, np.arange(len(X))))
    rec, ids = colmap_model(cams, images, X)
    assert (ids >= 0).all() and rec.num_points3D() == len(X)
    write_model(rec, tmp_path / "bin", tmp_path / "txt")
    for folder in ("bin", "txt"):
        back = read_model(tmp_path / folder)
        for i, cam in enumerate(cams):
            c = back.cameras[i + 1]
            assert np.allclose(c.params[:4], [cam.K[0, 0], cam.K[1, 1], cam.K[0, 2] + 0.5, cam.K[1, 2] + 0.5], atol=1e-12, rtol=0)
            assert np.allclose(c.params[4:], cam.dist, atol=1e-12, rtol=0)
            img = back.images[i + 1]
            assert np.abs(img.cam_from_world().rotation.matrix() - cam.R).max() < 1e-12
            # pycolmap's projection of every model point lands on its keypoint (in COLMAP pixels)
            for p in img.points2D:
                uv = np.asarray(img.project_point(back.points3D[p.point3D_id].xyz)).reshape(2)
                assert np.abs(uv - np.asarray(p.xy).reshape(2)).max() < 1e-6


def test_tracks_min_length_and_non_finite_points_are_left_out():
    cams = [_camera(), _camera()]
    X = _points(4)
    X[3] = np.nan
    uv = cams[0].project(np.nan_to_num(X))[0]
    images = [ImageKeypoints(0, "a", uv, np.array([0, 1, 2, 3])), ImageKeypoints(1, "b", uv[:2], np.array([0, -1]))]
    rec, ids = colmap_model(cams, images, X, min_track=2)
    assert ids.tolist() == [1, -1, -1, -1]
    assert len(rec.images[2].points2D) == 2 and rec.compute_num_observations() == 2
    _, ids1 = colmap_model(cams, images, X, min_track=1)
    assert (ids1[:3] >= 0).all() and ids1[3] == -1


def test_offset_applied_once():
    uv = np.array([[0.0, 0.0], [10.25, 3.5]])
    assert np.array_equal(to_colmap_pixels(uv), uv + 0.5)

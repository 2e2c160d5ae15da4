"""The annotation page's geometry on its own: epipolar curves bent by distortion, reprojection errors, projections."""

from __future__ import annotations

import numpy as np

from tests.commands.test_annotate_server import distance_to_polyline
from tests.support.annotate_rig import true_cameras, true_points
from workbench.commands.annotate.geometry import epipolar_curve, projected_points, reprojection_errors
from workbench.core.camera import Camera


def strongly_distorted(cam: Camera) -> Camera:
    return Camera(cam.name, cam.width, cam.height, cam.K, cam.R, cam.t, dist=np.array([-0.6, 0.4, 0.002, -0.002]), model="OPENCV")


def test_the_epipolar_curve_follows_the_lens_through_the_match():
    """With strong distortion the curve still meets the true match (it is the ray's image, not a straight line)."""
    right, center, _ = (strongly_distorted(c) for c in true_cameras())  # rig order: right, center, left
    _, X = true_points()
    for x in X[[8, 30, 36, 45]]:
        a, b = right.project(x[None])[0][0], center.project(x[None])[0][0]
        curve = epipolar_curve(right, a, center)
        assert len(curve) > 100 and distance_to_polyline(b, curve) < 0.05
    chord = np.linspace(curve[0], curve[-1], len(curve))
    assert np.max(np.linalg.norm(curve - chord, axis=1)) > 1.0  # bent: a straight line would be off by over a pixel


def test_a_ray_that_misses_the_other_image_has_no_curve():
    right, center, _ = true_cameras()
    R = np.diag([-1.0, 1.0, -1.0]) @ center.R  # at the centre camera, looking away from the head
    behind = Camera("behind", center.width, center.height, center.K, R, -R @ center.center)
    assert epipolar_curve(right, np.array([500.0, 500.0]), behind).shape == (0, 2)


def test_reprojection_errors_leave_out_a_point_behind_a_camera():
    cams = true_cameras()
    names, X = true_points()
    obs = np.stack([c.project(X)[0] for c in cams])
    obs[1, 0] = [-4000.0, 5000.0]  # far off: the rays of point 0 meet behind a camera or nowhere near
    obs[:, 1] = np.nan  # point 1 unmarked
    errors, message = reprojection_errors(cams, obs, names)
    assert np.nanmax(errors[:, 2:]) < 1e-6 and np.all(np.isnan(errors[:, 1]))
    assert message is None or message.startswith("not triangulated, the marks' rays meet behind a camera: 0")


def test_projected_points_keep_the_visible_ones():
    cam = true_cameras()[0]
    names, X = true_points()
    X = X.copy()
    X[0] = np.nan
    X[1] = cam.center + 10 * (cam.center - X[2])  # behind the camera
    got = projected_points(cam, names, X)
    assert names[0] not in got and names[1] not in got
    uv = cam.project(X[2:3])[0][0]
    assert np.array_equal(got[names[2]], uv)

"""Back faces (Eq. (6)), hidden surfaces by occlusion rays, image and mask bounds."""

import numpy as np

from tests.support.texture_scenes import scene_camera
from workbench.core.rayscene import RayScene
from workbench.texture.visibility import backfacing, in_mask, occluded, visible


def test_backface_on_a_sphere_matches_the_tangent_cone():
    rng = np.random.default_rng(0)
    r = 100.0
    N = rng.normal(size=(5000, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    P = r * N
    C = np.array([120.0, -40.0, 300.0])
    # A sphere point faces the camera exactly when it lies inside the tangent cone: P . C > r^2.
    assert np.array_equal(backfacing(N, P, C), P @ C < r * r)
    assert 0.2 < backfacing(N, P, C).mean() < 0.8


def _two_plates():
    """Plate A: z = 0, |x|,|y| <= 50.  Plate B: z = -100, |x|,|y| <= 200 (both facing +z)."""
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    V = np.vstack([quad * [50, 50, 1], quad * [200, 200, 1] + [0, 0, -100]])
    return RayScene(V, np.vstack([F, F + 4]))


def test_a_point_behind_another_surface_is_hidden():
    scene = _two_plates()
    C = np.array([0.0, 0.0, 500.0])
    P = np.array([[0, 0, -100], [150, 0, -100], [0, 0, 0], [30, 30, 0]], dtype=np.float64)
    assert occluded(scene, P, C).tolist() == [True, False, False, False]


def test_occlusion_stops_at_the_camera_centre():
    # Camera between the plates (inside the scene's bounding box): plate A lies beyond it.
    scene = _two_plates()
    C = np.array([0.0, 0.0, -50.0])
    assert not occluded(scene, np.array([[0.0, 0.0, -100.0]]), C)[0]
    # The same point seen from outside, through plate A, is hidden.
    assert occluded(scene, np.array([[0.0, 0.0, -100.0]]), np.array([0.0, 0.0, 50.0]))[0]


def test_visible_drops_back_faces_hidden_points_and_points_outside_the_image():
    scene = _two_plates()
    cam = scene_camera("c", (0, 0, 500), f=400, size=(200, 200))
    P = np.array([[0, 0, -100], [150, 0, -100], [0, 0, 0], [190, 190, -100]], dtype=np.float64)
    front = np.array([True, True, True, True])
    sel, uv = visible(scene, cam, P, front)
    # (190, 190, -100) projects outside the 200 px image; (0, 0, -100) is behind plate A.
    assert sel.tolist() == [1, 2]
    assert np.allclose(uv[1], [99.5, 99.5])
    sel, _ = visible(scene, cam, P, np.array([True, False, False, True]))
    assert sel.tolist() == []


def test_in_mask_uses_the_nearest_pixel_and_rejects_outside_and_nan():
    mask = np.zeros((10, 20), dtype=bool)
    mask[2:5, 3:8] = True
    uv = np.array([[3.0, 2.0], [7.4, 4.4], [7.6, 4.0], [2.6, 3.0], [-1, -1], [np.nan, 3], [25, 3]])
    assert in_mask(mask, uv).tolist() == [True, True, False, True, False, False, False]

"""The photometric data term alone: patch NCC along the normal, visibility, the views' checks."""

import numpy as np
import pytest

from tests.refine.conftest import PLANE_OFFSET_MM
from tests.refine.scenes import grid_plane
from workbench.core.errors import FieldError
from workbench.core.mesh import vertex_normals
from workbench.core.rayscene import RayScene
from workbench.refine.photometric import Probe, measure_offsets, tangent_frames
from workbench.refine.surface import DEFAULT_SCHEDULE, refine_surface
from workbench.refine.views import bilinear, make_views
from workbench.refine.visibility import seeing


def _measure_rounds(V, F, views, schedule=DEFAULT_SCHEDULE):
    """The data term's coarse-to-fine rounds without the smoothness prior: each round searches
    around the previous round's own measurement."""
    N = vertex_normals(V, F)
    seen = seeing(RayScene(V, F), views, V, N)
    d = np.zeros(len(V))
    for search in schedule:
        m = measure_offsets(Probe(V, N, d, N), views, seen, search)
        d = np.where(m.confidence > 0, m.target, d)
    return d, m


def test_plane_offset_along_the_normal_is_recovered_to_5_hundredths_of_a_mm(plane_views):
    V, F = grid_plane(40.0, 2.5)
    d, m = _measure_rounds(V, F, plane_views)
    err = np.abs(d - PLANE_OFFSET_MM)
    assert np.all(m.views == 3)
    assert np.median(err) < 0.05 and np.percentile(err, 90) < 0.1
    assert np.median(m.confidence) > 0.9 and np.nanmedian(m.ncc) > 0.95


def test_a_patch_without_texture_gets_no_confidence_and_the_refinement_says_so(cameras):
    # Texture only in a border the small plane never projects onto: constant where it matters.
    imgs = []
    for k in range(len(cameras)):
        img = np.full((cameras[k].height, cameras[k].width, 3), 120, np.uint8)
        img[:8] = np.random.default_rng(k).integers(0, 255, size=img[:8].shape)
        imgs.append(img)
    views = make_views(cameras, imgs)
    V, F = grid_plane(20.0, 2.5)
    _, m = _measure_rounds(V, F, views, DEFAULT_SCHEDULE[:1])
    assert np.all(m.views >= 2) and np.all(m.confidence == 0)
    with pytest.raises(FieldError, match="no skin vertex found a photometric match") as e:
        refine_surface(V, F, np.ones(len(V), bool), views)
    assert e.value.field == "images"


def test_one_camera_a_constant_image_and_a_wrong_size_are_refused(cameras):
    rng = np.random.default_rng(0)
    imgs = [rng.integers(0, 255, size=(c.height, c.width, 3), dtype=np.uint8) for c in cameras]
    with pytest.raises(FieldError, match="at least 2 calibrated cameras") as e:
        make_views(cameras[:1], imgs[:1])
    assert e.value.field == "cameras"
    with pytest.raises(FieldError, match="constant") as e:
        make_views(cameras[:2], [imgs[0], np.zeros_like(imgs[1])])
    assert e.value.field == "images[1]"
    with pytest.raises(FieldError, match="its image") as e:
        make_views(cameras[:2], [imgs[0], imgs[1][:-1]])
    assert e.value.field == "images[1]"


def test_points_a_camera_cannot_see_are_not_matched_in_it(cameras, plane_views):
    V, F = grid_plane(30.0, 2.5)
    # An occluder in front of the left half, between the plane and every camera.
    Vo, Fo = grid_plane(60.0, 60.0, z=20.0)
    Vo[:, 0] = np.where(Vo[:, 0] > 0, -10.0, Vo[:, 0] - 70.0)
    scene = RayScene(np.vstack([V, Vo]), np.vstack([F, Fo + len(V)]))
    N = vertex_normals(V, F)
    seen = seeing(scene, plane_views, V, N)
    assert not seen[:, V[:, 0] < -25].any()
    assert seen[:, V[:, 0] > 25].all()
    back = seeing(RayScene(V, F), plane_views, V, -N)
    assert not back.any()


def test_tangent_frames_are_orthonormal_and_bilinear_lookup_is_exact_on_a_ramp():
    N = np.random.default_rng(0).normal(size=(50, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    t1, t2 = tangent_frames(N)
    for a, b in ((t1, t2), (t1, N), (t2, N)):
        assert np.abs(np.einsum("ij,ij->i", a, b)).max() < 1e-12
    assert np.allclose(np.einsum("ij,ij->i", np.cross(t1, t2), N), 1.0)
    img = (np.arange(20)[None, :] * 0.5 + np.arange(10)[:, None] * 2.0).astype(np.float32)
    x, y = np.array([0.0, 3.25, 18.9]), np.array([0.0, 7.5, 2.1])
    assert np.allclose(bilinear(img, x, y), 0.5 * x + 2.0 * y, atol=1e-5)

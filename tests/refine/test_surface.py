"""The whole refinement: rendered sphere and plane, a perturbed fit, unseen regions, card parts, flips."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from tests.refine.conftest import PLANE_OFFSET_MM, SPHERE_OFFSET_MM, SPHERE_RADIUS_MM
from tests.refine.scenes import grid_plane, icosphere
from workbench.core.mesh import face_cross, flipped, vertex_normals
from workbench.generic.model import GenericModel, LinearMuscle
from workbench.render.raycast import render
from workbench.refine.card import refine_model
from workbench.refine.extend import extend_displacement, unflip
from workbench.refine.prior import PriorOptions, laplacian, solve_offsets
from workbench.refine.surface import OffsetTargets, refine_surface, search_directions, targets_along_normals
from workbench.refine.views import make_views

TRUE_RADIUS = SPHERE_RADIUS_MM + SPHERE_OFFSET_MM


@pytest.fixture(scope="module")
def sphere_with_eye(sphere_views):
    """The fitted sphere (radius 50, 2562 vertices) plus an 'eyeball' (a small sphere inside,
    not skin), refined against renders of the radius-51 sphere."""
    V, F = icosphere(4, SPHERE_RADIUS_MM)
    Ve, Fe = icosphere(2, 8.0, center=(0.0, 0.0, 35.0))
    VV, FF = np.vstack([V, Ve]), np.vstack([F, Fe + len(V)])
    skin = np.r_[np.ones(len(V), bool), np.zeros(len(Ve), bool)]
    return VV, FF, skin, refine_surface(VV, FF, skin, sphere_views)


def _radial_error(X):
    return np.abs(np.linalg.norm(X, axis=1) - TRUE_RADIUS)


def test_sphere_offset_is_recovered_to_5_hundredths_of_a_mm_median(sphere_with_eye):
    V, F, skin, r = sphere_with_eye
    seen = skin & (r.views >= 2)
    err = _radial_error(r.V[seen])
    assert seen.sum() > 800
    assert np.median(err) < 0.05 and np.percentile(err, 95) < 0.12
    assert len(r.info["rounds"]) == 4 and r.info["flipped"] == 0
    assert all(row["matched"] > 700 and np.isfinite(row["energies"]["total"]) for row in r.info["rounds"])
    assert np.median(r.confidence[seen]) > 0.8
    info = json.loads(json.dumps(r.info))  # refine.json material as it is
    assert set(info["rounds"][0]["seconds"]) == {"visibility", "data", "solve"} and info["skin"] == int(skin.sum())


def test_card_parts_move_with_the_skin_around_them(sphere_with_eye):
    V, F, skin, r = sphere_with_eye
    eye = r.displacement[~skin]
    assert np.abs(eye - eye.mean(axis=0)).max() < 0.25  # almost rigid (8 mm ball, smooth field)
    front = skin & (V[:, 2] > 40.0)
    assert np.linalg.norm(eye.mean(axis=0) - r.displacement[front].mean(axis=0)) < 0.3
    assert eye.mean(axis=0)[2] > 0.5  # it follows the skin forwards
    assert r.confidence[~skin].max() == 0 and r.views[~skin].max() == 0


def test_a_fit_perturbed_by_a_smooth_field_is_refined_back_to_the_truth(sphere_views):
    V, F = icosphere(4, TRUE_RADIUS)
    field = 1.5 * np.sin(V[:, 0] / 12.0) * np.cos(V[:, 1] / 15.0) - 0.5
    Vp = V + field[:, None] * vertex_normals(V, F)
    r = refine_surface(Vp, F, np.ones(len(V), bool), sphere_views)
    seen = r.views >= 2
    before, after = _radial_error(Vp[seen]), _radial_error(r.V[seen])
    assert np.median(before) > 0.5
    assert np.median(after) < 0.05 and np.median(after) < np.median(before) / 15
    assert np.percentile(after, 95) < np.percentile(before, 95) / 8


@pytest.fixture(scope="module")
def half_masked(cameras, plane_views):
    """The plane refined with head masks that cover only x < 0 of the true plane (1.3 mm in front)."""
    Vh, Fh = grid_plane(200.0, 5.0, z=PLANE_OFFSET_MM)
    keep = np.all(Vh[Fh][:, :, 0] <= 0.0, axis=1)
    masks = [render(Vh, Fh[keep], cam, supersample=1).mask for cam in cameras]
    views = make_views(cameras, _images(plane_views), masks)
    V, F = grid_plane(100.0, 2.5, half_y_mm=25.0)
    return V, F, views


def _images(views):
    """The level-0 grey images of ``views`` (make_views takes grey images too)."""
    return [p[0] for p in views.pyramids]


def test_vertices_no_two_cameras_see_keep_the_fit_beyond_the_smooth_blend(half_masked):
    V, F, views = half_masked
    r = refine_surface(V, F, np.ones(len(V), bool), views)
    seen = r.views >= 2
    assert seen.any() and not seen[V[:, 0] > 5.0].any()
    assert np.all(r.confidence[~seen] == 0)
    err = np.abs(r.offset[seen & (V[:, 0] < -10)] - PLANE_OFFSET_MM)
    assert np.median(err) < 0.05
    far = cKDTree(V[seen]).query(V)[0]
    # The blend: the displacement decays over (lambda / mu)^(1/4) ~ 5 edges (13 mm here).
    assert np.abs(r.offset[far > 60.0]).max() < 0.05
    assert np.abs(r.offset[far > 30.0]).max() < 0.3


def test_extra_offset_targets_join_the_data_term(half_masked):
    V, F, views = half_masked
    tip = np.flatnonzero(V[:, 0] > 80.0)
    extra = OffsetTargets(tip, np.full(len(tip), -2.0), np.ones(len(tip)))
    r = refine_surface(V, F, np.ones(len(V), bool), views, extra=lambda X: extra)
    assert np.abs(r.offset[tip] + 2.0).max() < 0.1
    assert all(row["extra_targets"] == len(tip) for row in r.info["rounds"])


def test_3d_targets_become_offsets_along_the_search_directions():
    V, F = icosphere(2, 10.0)
    N = search_directions(V, F, np.ones(len(V), bool))
    idx = np.array([0, 5])
    sideways = np.cross(N[idx], [0.0, 0.0, 1.0])  # perpendicular to the normal: no offset
    t = targets_along_normals(V, N, idx, V[idx] + N[idx] + 0.3 * sideways, 2.0)
    assert np.allclose(t.offsets, 1.0, atol=1e-9) and np.array_equal(t.weights, [2.0, 2.0])


def test_anchors_hold_their_vertices_softly_at_the_fit(plane_views):
    V, F = grid_plane(30.0, 2.5)
    anchors = np.array([0, len(V) // 2, len(V) - 1])
    r = refine_surface(V, F, np.ones(len(V), bool), plane_views, anchors=anchors)
    free = np.setdiff1d(np.arange(len(V)), anchors)
    assert np.median(np.abs(r.offset[free] - PLANE_OFFSET_MM)) < 0.1
    assert np.abs(r.offset[anchors]).max() < 0.6 * PLANE_OFFSET_MM


def test_the_prior_follows_confident_data_and_fills_the_rest_smoothly():
    V, F = grid_plane(20.0, 2.0)
    for kind in ("cotangent", "uniform"):
        L = laplacian(V, F, kind)
        assert np.abs(np.asarray(L.sum(axis=1))).max() < 1e-9
        flat = solve_offsets(L, np.full(len(V), 1.2), np.ones(len(V)), np.array([], int), PriorOptions(laplacian=kind))
        assert np.abs(flat.offset - 1.2).max() < 1e-6  # a constant offset costs nothing
        ramp = 0.05 * V[:, 0] + 1.0
        half = V[:, 0] < 0
        s = solve_offsets(L, ramp, half.astype(float), np.array([], int), PriorOptions(laplacian=kind))
        assert np.median(np.abs(s.offset[half] - ramp[half])) < 0.02
        E = np.vstack([F[:, [0, 1]], F[:, [1, 2]]])
        assert np.abs(s.offset[E[:, 0]] - s.offset[E[:, 1]]).max() < 0.15  # no step where the data end
        assert s.offset[~half].max() < ramp[half].max() + 0.2 and s.energies["total"] > 0  # no extrapolation
    with pytest.raises(ValueError, match="laplacian"):
        laplacian(V, F, "graph")
    # A vertex in no triangle (a zero row of L), seen but unmatched: the system stays definite.
    Vx = np.vstack([V, [[50.0, 0.0, 0.0]]])
    c = np.r_[np.ones(len(V)), 0.0]
    s = solve_offsets(laplacian(Vx, F), np.r_[np.ones(len(V)), 0.0], c, np.array([], int), unseen=np.zeros(len(Vx), bool))
    assert np.all(np.isfinite(s.offset)) and abs(s.offset[-1]) < 1e-9


def test_the_robust_reweighting_discounts_false_matches():
    V, F = grid_plane(30.0, 2.0)
    truth = 0.02 * V[:, 0] + 1.0
    target = truth.copy()
    bad = np.random.default_rng(3).choice(len(V), 15, replace=False)
    target[bad] += 2.0  # false matches, 2 mm off
    c, none = np.ones(len(V)), np.array([], int)
    plain = solve_offsets(laplacian(V, F), target, c, none)
    robust = solve_offsets(laplacian(V, F), target, c, none, robust_mm=0.15)
    assert robust.energies["downweighted"] >= 15 and plain.energies["downweighted"] == 0
    assert np.abs(robust.offset - truth).max() < 0.5 * np.abs(plain.offset - truth).max()


def test_unflip_undoes_a_fold_and_extension_is_the_identity_on_the_skin():
    V, F = grid_plane(10.0, 5.0)
    V1 = V.copy()
    centre = np.argmin(np.linalg.norm(V, axis=1))
    V1[centre, 0] += 12.0  # pushes the centre vertex over its neighbours: folds triangles
    assert flipped(face_cross(V, F), V1, F).any()
    X, n = unflip(V, V1, F)
    assert not flipped(face_cross(V, F), X, F).any() and n >= 1
    assert np.allclose(X[np.arange(len(V)) != centre], V[np.arange(len(V)) != centre], atol=6.0)
    D = np.random.default_rng(0).normal(size=V.shape)
    assert np.array_equal(extend_displacement(V, F, D, np.ones(len(V), bool)), D)


def test_a_part_joined_to_the_skin_follows_it_without_a_step_at_the_seam(plane_views):
    V, F = grid_plane(30.0, 2.5)
    skin = ~((np.abs(V[:, 0]) < 6.0) & (np.abs(V[:, 1]) < 6.0))  # a 'cavity' in the middle of the skin
    r = refine_surface(V, F, skin, plane_views)
    assert np.abs(r.displacement[~skin, 2] - PLANE_OFFSET_MM).max() < 0.1
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    seam = E[skin[E[:, 0]] != skin[E[:, 1]]]
    step = np.linalg.norm(r.displacement[seam[:, 0]] - r.displacement[seam[:, 1]], axis=1)
    assert step.max() < 0.05 and r.info["flipped"] == 0
    assert np.all(r.offset[~skin] == 0) and np.all(r.views[~skin] == 0)


def test_a_card_is_refined_with_its_muscles_and_jaw_axis_carried_along(sphere_views):
    V, F = icosphere(4, SPHERE_RADIUS_MM)
    Ve, Fe = icosphere(2, 8.0, center=(0.0, 0.0, 35.0))
    VV, FF = np.vstack([V, Ve]), np.vstack([F, Fe + len(V)]).astype(np.int32)
    front = int(np.argmax(V[:, 2]))
    muscle = LinearMuscle("m", attachment=np.array([0.0, 0.0, 40.0]), insertion=V[front].copy(), zone_deg=40.0, rs_mm=2.0, rf_mm=8.0)
    card = GenericModel(V=VV, F=FF, UV=np.zeros((len(VV), 2)), FUV=FF.copy(), landmarks={"tip": front},
                        jaw_weights=np.zeros(len(VV)), jaw_axis=np.array([[-30.0, -10.0, 0.0], [30.0, -10.0, 0.0]]),
                        regions={"face": np.arange(len(V)), "eyeballs": np.arange(len(V), len(VV))}, muscles=[muscle])
    moved, r = refine_model(card, sphere_views)
    assert np.array_equal(moved.V, r.V) and r.info["flipped"] == 0
    assert np.array_equal(moved.F, card.F) and moved.landmarks == card.landmarks
    # The insertion sits on the skin: it follows the skin there (the anchor holds the tip vertex back a little).
    m = moved.muscles[0]
    assert 0.3 < m.insertion[2] - muscle.insertion[2] < 1.2
    assert m.attachment[2] > muscle.attachment[2] + 0.3  # inside, carried forward with the skin around it
    assert np.all(np.isfinite(moved.jaw_axis)) and np.abs(moved.jaw_axis - card.jaw_axis).max() < 1.5

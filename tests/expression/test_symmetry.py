"""Mirror symmetry of the card's muscles: a mirrored activation gives the mirrored shape."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.expression.pose import ExpressionRig
from workbench.expression.presets import Expression
from workbench.generic.model import default_card_path, load_model

FLIP = np.array([-1.0, 1.0, 1.0])


@pytest.fixture(scope="module")
def rig():
    return ExpressionRig(load_model(default_card_path()))


def _mirrored_field(V, F, d, points):
    """The displacement field d (#V, 3) interpolated (barycentric, on the closest surface point)
    at the mirror images of ``points``, mirrored back: what a mirror-symmetric head would show."""
    from workbench.core.rayscene import RayScene

    skin = F
    q, prim, _ = RayScene(V, skin).closest(points * FLIP)
    T = V[skin[prim]]
    v0, v1, v2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0], q - T[:, 0]
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = d00 * d11 - d01 * d01
    b1, b2 = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    b = np.stack([1 - b1 - b2, b1, b2], axis=1)
    return np.einsum("ij,ijk->ik", b, d[skin[prim]]) * FLIP


def test_card_muscles_are_exact_mirror_images(rig):
    by = {m.name: m for m in rig.model.muscles}
    for name, m in by.items():
        if not name.endswith("_l"):
            continue
        r = by[name[:-2] + "_r"]
        if hasattr(m, "semi_axes_mm"):
            np.testing.assert_allclose(r.center, m.center * FLIP, atol=1e-5)
            for k in range(3):  # each axis mirrored, up to its sign
                assert abs(abs(r.axes[k] @ (m.axes[k] * FLIP)) - 1.0) < 1e-5
        else:
            np.testing.assert_allclose(r.attachment, m.attachment * FLIP, atol=1e-5)
            np.testing.assert_allclose(r.insertion, m.insertion * FLIP, atol=1e-5)


@pytest.mark.parametrize("muscles", [{"zygomatic_major": 1.0}, {"orbicularis_oculi": 1.0}, {"frontalis_outer": 1.0},
                                     {"depressor_anguli_oris": 1.0}])
def test_mirrored_activation_gives_mirrored_displacement(rig, muscles):
    left = Expression("l", {f"{k}_l": v for k, v in muscles.items()})
    right = Expression("r", {f"{k}_r": v for k, v in muscles.items()})
    # the muscle field (and the lid turn): exact mirror images, up to the interpolation
    dl = rig.muscle_displacement(left)[0] + rig.lid_displacement(left)
    dr = rig.muscle_displacement(right)[0] + rig.lid_displacement(right)
    scale = np.abs(dl).max()
    assert scale > 1.0 and abs(np.abs(dr).max() - scale) < 0.05 * scale
    moved = np.flatnonzero(np.linalg.norm(dl, axis=1) > 0.01 * scale)
    assert np.mean(rig.V[moved, 0] > 0) > 0.95  # a left muscle moves the left side (and the lips past the midline)
    err = np.linalg.norm(dl[moved] - _mirrored_field(rig.V, rig.F, dr, rig.V[moved]), axis=1)
    assert np.percentile(err, 95) < 0.05 * scale and np.median(err) < 0.01 * scale


def test_blink_closes_both_eyes_alike(rig):
    from workbench.expression.measure import lid_gaps
    from workbench.expression.presets import load_presets

    X = rig.pose(load_presets()["blink"]).X
    g = lid_gaps(X, rig.F, rig.model.regions["eyeballs"], rig.model.landmarks, V_ref=rig.V)
    g0 = lid_gaps(rig.V, rig.F, rig.model.regions["eyeballs"], rig.model.landmarks)
    assert min(g0.values()) > 6.0 and max(g.values()) < 0.5, g  # the lids meet (< 0.5 mm of eye showing)


def _corners(rig, X):
    lm = rig.model.landmarks
    return np.array([X[lm[k]] - rig.V[lm[k]] for k in ("48", "54")])


def _assert_symmetric_smile(rig):
    from workbench.expression.pose import inverted_triangles
    from workbench.expression.presets import load_presets

    X = rig.pose(load_presets()["smile"]).X
    d = _corners(rig, X)
    size = np.linalg.norm(d, axis=1)
    assert inverted_triangles(rig.V, X, rig.F) == 0
    assert size.min() > 8.0 and size.min() > 0.8 * size.max(), size  # both corners, alike (K = 10.8 mm)
    assert np.all(d[:, 1] > 4.0), d  # up
    assert d[0, 0] < -2.0 and d[1, 0] > 2.0, d  # and out, each to its own side


def test_smile_moves_both_mouth_corners_alike(rig):
    """The smile's corners (iBUG 48, 54) move up and out by the same amount: the cavity lining
    behind the slit and a sliver beside a corner must not make the fold guard cut one side
    (the cavity fade and the sliver hinges, docs/method.md#fold-guard)."""
    _assert_symmetric_smile(rig)


def test_smile_stays_symmetric_on_an_asymmetric_fit(rig):
    """The same on a head warped unevenly (wider, sheared, its left side forward), as a fit is."""
    warped = rig.model.warp(lambda X: X * np.array([1.08, 0.97, 1.0]) + np.c_[0.02 * X[:, 1], 0 * X[:, 0], 0.03 * X[:, 0]])
    _assert_symmetric_smile(ExpressionRig(warped))

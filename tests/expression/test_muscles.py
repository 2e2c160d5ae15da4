"""Waters muscles, Eq. (7)-(11): hand-computed displacements at chosen points, zones, signs."""

from __future__ import annotations


import numpy as np
import pytest

from workbench.expression.muscles import (
    angular_falloff,
    expression_displacement,
    linear_muscle_displacement,
    muscle_displacement,
    radial_falloff,
    sheet_muscle_displacement,
    sphincter_displacement,
)
from workbench.generic.model import LinearMuscle, SheetMuscle, Sphincter


# the card's own muscle types, under the short names these tests use
Linear, Ring = LinearMuscle, Sphincter


# V1 at the origin, axis +x, Omega = 60 deg (half-angle 30), Rs = 10, Rf = 20.
MUSCLE = Linear("m", np.zeros(3), np.array([10.0, 0, 0]), 60.0, 10.0, 20.0)
RING = Ring("o", np.zeros(3), np.eye(3), (20.0, 10.0))


def polar(D, mu_deg):
    mu = np.deg2rad(mu_deg)
    return np.array([D * np.cos(mu), D * np.sin(mu), 0.0])


def test_inside_rs_on_axis_by_hand():
    P = np.array([[5.0, 0, 0]])
    # mu = 0 -> A = 1; D = 5 -> R = cos((1 - 5/10) pi/2) = cos(pi/4)
    R = np.cos(np.pi / 4)
    assert radial_falloff(np.array([5.0]), 10, 20)[0] == pytest.approx(R)
    paper = linear_muscle_displacement(P, MUSCLE, 0.1, "paper")
    np.testing.assert_allclose(paper, [[0.1 * R * -5.0, 0, 0]], atol=1e-12)
    waters = linear_muscle_displacement(P, MUSCLE, 2.0, "waters")
    np.testing.assert_allclose(waters, [[-2.0 * R, 0, 0]], atol=1e-12)


def test_between_rs_and_rf_off_axis_by_hand():
    P = polar(15.0, 15.0)[None]
    # A = cos(15/30 pi/2) = cos(pi/4); R = cos((15-10)/(20-10) pi/2) = cos(pi/4); A R = 1/2
    assert angular_falloff(P, MUSCLE.attachment, MUSCLE.insertion, 60.0)[0] == pytest.approx(np.cos(np.pi / 4))
    np.testing.assert_allclose(linear_muscle_displacement(P, MUSCLE, 0.1, "paper"), 0.1 * 0.5 * -P, atol=1e-12)
    np.testing.assert_allclose(linear_muscle_displacement(P, MUSCLE, 3.0, "waters"), 3.0 * 0.5 * -P / 15.0, atol=1e-12)


@pytest.mark.parametrize("P", [polar(10.0, 40.0), polar(15.0, -31.0), polar(25.0, 0.0), polar(20.001, 0.0),
                               polar(10.0, 180.0), np.zeros(3)])
def test_no_motion_outside_cone_beyond_rf_and_at_v1(P):
    for form in ("paper", "waters"):
        np.testing.assert_array_equal(linear_muscle_displacement(P[None], MUSCLE, 5.0, form), 0.0)


def test_linear_field_is_continuous_across_zone_boundary():
    inside = np.array([polar(15.0, 29.999), polar(19.999, 0.0), polar(1e-4, 0.0)])
    d = linear_muscle_displacement(inside, MUSCLE, 5.0, "waters")
    assert 0 < np.linalg.norm(d, axis=1).min() and np.linalg.norm(d, axis=1).max() < 1e-3
    on = np.array([polar(20.0, 0.0), polar(12.0, 30.0)])  # Eq. (8)/(10) are cos(pi/2) = 0 there
    np.testing.assert_allclose(linear_muscle_displacement(on, MUSCLE, 5.0, "waters"), 0.0, atol=1e-12)


def test_positive_k_contracts_towards_attachment():
    rng = np.random.default_rng(0)
    P = rng.uniform(-20, 20, (4000, 3))
    for form in ("paper", "waters"):
        d = linear_muscle_displacement(P, MUSCLE, 0.5 if form == "paper" else 2.0, form)
        moved = np.linalg.norm(d, axis=1) > 0
        assert moved.sum() > 100
        assert np.all(np.linalg.norm(P[moved] + d[moved], axis=1) < np.linalg.norm(P[moved], axis=1))


def test_sphincter_centre_edge_and_inside_by_hand():
    P = np.array([[0.0, 0, 0], [20.0, 0, 0], [0, 10.0, 0], [10.0, 0, 0], [6.0, 4.0, 0]])
    d = sphincter_displacement(P, RING, 0.2)
    # centre: P - C = 0; edge: f = 1 - sqrt(l_M^2 p_m^2 + l_m^2 p_M^2)/(l_M l_m) = 0
    np.testing.assert_array_equal(d[:3], 0.0)
    # (10, 0): f = 1 - sqrt(100 * 100)/200 = 1/2 -> -K f (P - C) = -0.2 * 0.5 * (10, 0, 0)
    np.testing.assert_allclose(d[3], [-1.0, 0, 0], atol=1e-12)
    # (6, 4): f = 1 - sqrt(400*16 + 100*36)/200 = 1/2
    np.testing.assert_allclose(d[4], [-0.6, -0.4, 0], atol=1e-12)
    # Eq. (11) as printed with K -> -K gives the same in the plane
    f = 1 - np.sqrt(20**2 * P[:, 1] ** 2 + 10**2 * P[:, 0] ** 2) / (20 * 10)
    np.testing.assert_allclose(d, (-0.2 * np.clip(f, 0, None))[:, None] * P, atol=1e-12)


def test_sphincter_slab_outside_and_off_plane():
    P = np.array([[10.0, 0, 5.0], [10.0, 0, 10.0], [0, 10.5, 0], [21.0, 0, 0]])
    d = sphincter_displacement(P, RING, 0.2)
    np.testing.assert_allclose(d[0], [-1.0 * np.cos(np.pi / 4), 0, 0], atol=1e-12)  # taper at depth/2
    np.testing.assert_array_equal(d[1:], 0.0)


def test_sphincter_is_frame_equivariant():
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    C = np.array([3.0, -2.0, 7.0])
    ring = Ring("o", C, (Q @ np.eye(3).T).T, (20.0, 10.0))
    P = rng.uniform(-20, 20, (300, 3))
    P[:, 2] *= 0.3
    np.testing.assert_allclose(sphincter_displacement(P @ Q.T + C, ring, 0.3),
                               sphincter_displacement(P, RING, 0.3) @ Q.T, atol=1e-12)


def test_zero_activation_and_sum_of_muscles():
    rng = np.random.default_rng(2)
    P = rng.uniform(-25, 25, (400, 3))
    ms = [MUSCLE, RING]
    np.testing.assert_array_equal(expression_displacement(P, ms, {}), 0.0)
    np.testing.assert_array_equal(expression_displacement(P, ms, {"m": 0.0, "o": 0.0}), 0.0)
    both = expression_displacement(P, ms, {"m": 2.0, "o": 0.3})
    np.testing.assert_allclose(both, linear_muscle_displacement(P, MUSCLE, 2.0) + sphincter_displacement(P, RING, 0.3))
    still = np.zeros(len(P), bool)
    still[::2] = True
    held = expression_displacement(P, ms, {"m": 2.0, "o": 0.3}, movable=~still)
    np.testing.assert_array_equal(held[still], 0.0)
    np.testing.assert_array_equal(held[~still], both[~still])


def test_paper_and_waters_forms_agree_at_unit_distance_scale():
    P = np.array([polar(d, 10.0) for d in (4.0, 9.0, 13.0, 18.0)])
    D = np.linalg.norm(P, axis=1)
    paper = linear_muscle_displacement(P, MUSCLE, 0.1, "paper")
    waters = linear_muscle_displacement(P, MUSCLE, 0.1, "waters")
    np.testing.assert_allclose(paper, waters * D[:, None], atol=1e-12)
    with pytest.raises(ValueError):
        linear_muscle_displacement(P, MUSCLE, 0.1, "sheet")


# bony edge through the origin, skin edge through (0, 10, 0): fibres pull along -y; W = 8, Rf = 20, depth 5
SHEET = SheetMuscle("s", np.zeros(3), np.array([0.0, 10.0, 0.0]), np.array([1.0, 0.0, 0.0]), 8.0, 20.0, 5.0)


def test_sheet_muscle_by_hand():
    P = np.array([[0.0, 10.0, 0.0], [2.0, 5.0, 0.0], [0.0, 15.0, 2.5], [-2.0, 15.0, 0.0]])
    d = sheet_muscle_displacement(P, SHEET, 2.0)
    # on the skin edge: s = Rs = 10 -> R = 1, on the centre line X = 1, in the sheet t = 1: K u
    np.testing.assert_allclose(d[0], [0.0, -2.0, 0.0], atol=1e-12)
    # s = 5: R = cos((1 - 5/10) pi/2) = cos(pi/4); c = 2: X = cos(pi/2 * 2/4) = cos(pi/4) -> K/2
    np.testing.assert_allclose(d[1], [0.0, -1.0, 0.0], atol=1e-12)
    # s = 15: R = cos((15 - 10)/(20 - 10) pi/2) = cos(pi/4); h = 2.5: t = cos(pi/4) -> K/2
    np.testing.assert_allclose(d[2], [0.0, -1.0, 0.0], atol=1e-12)
    # every fibre pulls the same way (a linear muscle would pull towards one point)
    assert np.allclose(d[3, [0, 2]], 0.0) and d[3, 1] < 0
    # the paper's form: K s u, here K = 0.1 at s = 10
    np.testing.assert_allclose(sheet_muscle_displacement(P[:1], SHEET, 0.1, form="paper")[0], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(muscle_displacement(P, SHEET, 2.0), d)


def test_sheet_muscle_zone_edges_are_zero():
    P = np.array([[4.0, 5.0, 0.0], [0.0, -1.0, 0.0], [0.0, 20.0, 0.0], [0.0, 5.0, 5.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(sheet_muscle_displacement(P, SHEET, 3.0), 0.0)
    # continuous across the side: just inside is nearly 0
    assert np.abs(sheet_muscle_displacement(np.array([[3.999, 10.0, 0.0]]), SHEET, 3.0)).max() < 2e-3


def test_sphincter_bulge_by_hand():
    P = np.array([[0.0, 0, 0], [20.0, 0, 0], [10.0, 0, 0]])
    d = sphincter_displacement(P, RING, 0.2, bulge=2.0)
    np.testing.assert_array_equal(d[:2], 0.0)  # nothing at the centre nor on the ellipse
    # (10, 0): in the plane -K f p = -0.2 * 0.5 * 10 = -1 along x; out along the normal 2 * 1 = 2
    np.testing.assert_allclose(d[2], [-1.0, 0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(sphincter_displacement(P, RING, 0.2)[2], [-1.0, 0.0, 0.0], atol=1e-12)

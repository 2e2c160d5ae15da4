"""Expressions on the shipped generic head: lip-corner strain with springs, zones, the fit's warp, inversions."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.expression.muscles import angular_falloff, linear_muscle_displacement
from workbench.expression.pose import ExpressionRig, RigOptions, inverted_triangles
from workbench.expression.presets import Expression, load_presets
from workbench.generic.jaw import jaw_displacement


@pytest.fixture(scope="module")
def rig(generic_model):
    return ExpressionRig(generic_model)


def test_springs_cut_lip_corner_strain_by_half_at_20_degrees(rig):
    jaw = Expression("jaw20", {}, 20.0)
    without = rig.lip_corner_strain(rig.pose(jaw, springs=False).X)
    posed = rig.pose(jaw)
    with_ = rig.lip_corner_strain(posed.X)
    assert posed.relaxation is not None and posed.relaxation.converged
    assert np.percentile(without, 95) > 0.5  # the jaw alone over-stretches the corners
    assert np.percentile(with_, 95) <= 0.5 * np.percentile(without, 95)
    assert with_.max() < without.max()


def test_neutral_moves_nothing(rig):
    posed = rig.pose(load_presets()["neutral"])
    np.testing.assert_array_equal(posed.X, rig.V)
    zero = Expression("zero", {m.name: 0.0 for m in rig.model.muscles}, 0.0)
    np.testing.assert_array_equal(rig.pose(zero).X, rig.V)


def test_nothing_outside_a_muscle_zone_moves(generic_model):
    m = generic_model.muscle("zygomatic_major_l")
    V = generic_model.V
    d = linear_muscle_displacement(V, m, 10.0)
    D = np.linalg.norm(V - m.attachment, axis=1)
    A = angular_falloff(V, m.attachment, m.insertion, m.zone_deg)
    outside = (D > m.rf_mm) | (A == 0)
    assert outside.sum() > 0.9 * len(V) and (~outside).sum() > 50
    np.testing.assert_array_equal(d[outside], 0.0)
    assert np.all(np.linalg.norm(d[~outside & (D < m.rf_mm - 1)], axis=1) > 0)


def test_muscles_move_with_the_fit_warp(generic_model):
    s, t = 1.1, np.array([3.0, -2.0, 5.0])
    warped = generic_model.warp(lambda X: s * X + t)
    acts = {"zygomatic_major": 0.7, "frontalis_inner": 0.5, "orbicularis_oris": 0.6}
    a = ExpressionRig(generic_model, options=RigOptions(form="paper")).muscle_displacement(Expression("e", acts))[0]
    b = ExpressionRig(warped, options=RigOptions(form="paper")).muscle_displacement(Expression("e", acts))[0]
    # the paper's form is scale-equivariant: the warped head moves by s times as much
    np.testing.assert_allclose(b, s * a, atol=1e-6)
    c = ExpressionRig(generic_model).muscle_displacement(Expression("e", acts))[0]
    d = ExpressionRig(warped).muscle_displacement(Expression("e", acts))[0]
    lin = np.linalg.norm(c, axis=1) > 0
    assert lin.sum() > 100
    # Waters' form pulls by K mm: the linear part keeps its size (sphincter part scales)
    only_lin = {k: v for k, v in acts.items() if k != "orbicularis_oris"}
    c = ExpressionRig(generic_model).muscle_displacement(Expression("e", only_lin))[0]
    d = ExpressionRig(warped).muscle_displacement(Expression("e", only_lin))[0]
    np.testing.assert_allclose(d, c, atol=1e-6)


def test_every_preset_names_muscles_of_the_head(rig):
    for name, expr in load_presets().presets.items():
        _, missing = rig.muscle_displacement(expr)
        assert missing == [], f"{name}: {missing}"


def test_inverted_triangles_counts_flips(rig):
    X = rig.V.copy()
    f = rig.F[100]
    X[f[0]], X[f[1]] = rig.V[f[1]].copy(), rig.V[f[0]].copy()  # swap two corners: that face flips
    assert inverted_triangles(rig.V, X, rig.F) >= 1
    assert inverted_triangles(rig.V, rig.V + 5.0, rig.F) == 0


@pytest.mark.slow
def test_no_inverted_triangles_in_muscle_presets(rig):
    lib = load_presets()
    bad = {n: inverted_triangles(rig.V, rig.pose(e).X, rig.F) for n, e in lib.presets.items()
           if e.jaw_deg == 0 and e.muscles}
    assert len(bad) >= 7 and all(v == 0 for v in bad.values()), bad


@pytest.mark.slow
def test_no_inverted_triangles_in_jaw_presets(rig):
    """Muscles + jaw together fold nothing (the guard checks the combined shape), with and
    without the springs, and the guard leaves the jaw's opening of the lower lip whole."""
    lib = load_presets()
    jaw = {n: e for n, e in lib.presets.items() if e.jaw_deg != 0}
    assert {"broad_smile", "fear", "surprise", "jaw_open"} <= set(jaw)
    posed = {n: rig.pose(e) for n, e in jaw.items()}  # .driven: muscles + jaw before the springs
    bad = {n: (inverted_triangles(rig.V, p.driven, rig.F), inverted_triangles(rig.V, p.X, rig.F))
           for n, p in posed.items()}
    assert all(v == (0, 0) for v in bad.values()), bad
    lm = rig.model.landmarks
    for n in ("broad_smile", "fear"):
        e = jaw[n]
        dJ = jaw_displacement(rig.V, rig.model.jaw_weights, rig.model.jaw_axis, e.jaw_deg)
        X, dM, _ = rig.driven(e)
        raw, _ = rig.muscle_displacement(e)
        assert np.abs(dM - raw).max() > 0.1  # the guard did scale the muscle push here...
        carried = rig.model.jaw_weights >= 1.0
        np.testing.assert_allclose((X - rig.V - dM)[carried], dJ[carried], atol=1e-12)  # ...never the jaw
        lower = lm["57"]  # the lower lip's midpoint turns with the jaw by the full angle
        np.testing.assert_allclose(X[lower] - rig.V[lower], dJ[lower] + raw[lower], atol=1e-9)


def test_guard_without_the_jaw_misses_the_combined_folds(rig):
    """The folds of broad_smile / fear come only from muscles + jaw together: guarding the muscle
    field alone (on the neutral mesh) leaves some, at the presets' jaw angles or 1.5 x them (9, 12
    deg), which is what the combined guard fixes."""
    from workbench.expression.guard import fold_guard

    missed = 0
    for n in ("broad_smile", "fear"):
        e = load_presets()[n]
        raw, _ = rig.muscle_displacement(e)
        Xm, _, _ = fold_guard(rig.V, rig.F, rig.V, raw, adjacency=rig.adjacency)
        for jaw_deg in (e.jaw_deg, 1.5 * e.jaw_deg):
            dJ = jaw_displacement(rig.V, rig.model.jaw_weights, rig.model.jaw_axis, jaw_deg)
            assert inverted_triangles(rig.V, rig.V + dJ, rig.F) == 0  # the jaw alone folds nothing
            missed += inverted_triangles(rig.V, Xm + dJ, rig.F)
            X, _, _ = rig.driven(Expression(n, e.muscles, jaw_deg))
            assert inverted_triangles(rig.V, X, rig.F) == 0  # the combined guard leaves none
    assert missed > 0


def test_cached_basis_equals_the_pure_muscle_sum(generic_model, rig):
    from workbench.expression.muscles import expression_displacement
    from workbench.expression.presets import activations_for, contractions

    for name in ("broad_smile", "anger", "blink", "pucker"):
        e = load_presets()[name]
        acts, _ = activations_for(e, [m.name for m in generic_model.muscles])
        K = contractions(acts, generic_model.muscles, rig.gains, rig.form)
        bulge = {m.name: rig.gains.bulge_of(m.name) for m in generic_model.muscles}
        pure = expression_displacement(generic_model.V, generic_model.muscles, K, rig.form, rig.movable, bulge=bulge)
        np.testing.assert_allclose(rig.muscle_displacement(e)[0], pure, rtol=0, atol=1e-12)
        assert np.abs(pure).max() > 1.0
        np.testing.assert_array_equal(pure[~rig.movable], 0.0)  # the eyeballs stay rigid


@pytest.mark.slow
def test_springs_leave_the_upper_face_where_the_jaw_put_it(rig):
    """The relaxation acts around the lip corners only: skin farther than the reach's r1 from both
    corners (the upper lip's middle, the cheeks, the nose) is not dragged down by the springs."""
    lm = rig.model.landmarks
    jaw = Expression("jaw20", {}, 20.0)
    posed = rig.pose(jaw)
    moved = np.linalg.norm(posed.X - posed.driven, axis=1)
    corners = rig.V[[lm["48"], lm["54"]]]
    d = np.min(np.linalg.norm(rig.V[:, None, :] - corners[None], axis=2), axis=1)
    r0, r1 = rig.springs.corner_reach_mm
    assert np.all(moved[d >= r1] == 0.0)
    assert moved[d < r0].max() > 1.0  # the corners do relax
    assert moved[lm["51"]] == 0.0 and moved[lm["33"]] == 0.0
    everywhere = ExpressionRig(rig.model, options=RigOptions(springs=rig.springs.model_copy(update={"corner_reach_mm": None, "max_steps": 150})))
    p = everywhere.pose(jaw)
    assert np.linalg.norm(p.X - p.driven, axis=1)[d >= r1].max() > 5.0  # untapered, they drag the face (150 steps show it)

"""The lid turn (lids.py) and the lid-gap / protrusion measures on the shipped generic head."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.expression.lids import lid_displacement, lid_rigs
from workbench.expression.measure import lid_gaps, lip_protrusion


def test_neutral_eyes_are_open_and_equal(generic_model):
    g = lid_gaps(generic_model.V, generic_model.F, generic_model.regions["eyeballs"], generic_model.landmarks)
    assert 6.0 < g["l"] < 12.0 and abs(g["l"] - g["r"]) <= 0.2


def test_lid_turn_narrows_both_eyes_alike_and_keeps_the_eyeballs(generic_model):
    rigs = lid_rigs(generic_model.V, generic_model.F, generic_model.regions["eyeballs"], generic_model.landmarks)
    assert {r.side for r in rigs} == {"l", "r"}
    dV = lid_displacement(generic_model.V, rigs, {"l": 1.0, "r": 1.0})
    np.testing.assert_array_equal(dV[generic_model.regions["eyeballs"]], 0.0)
    g0 = lid_gaps(generic_model.V, generic_model.F, generic_model.regions["eyeballs"], generic_model.landmarks)
    g = lid_gaps(generic_model.V + dV, generic_model.F, generic_model.regions["eyeballs"], generic_model.landmarks, V_ref=generic_model.V)
    assert g["l"] < 0.2 * g0["l"] and g["r"] < 0.2 * g0["r"]
    # mirror symmetry of the turn: the rigs' full-closure angles match side to side
    l, r = (next(x for x in rigs if x.side == s) for s in "lr")
    assert abs(l.turn.max() - r.turn.max()) < np.deg2rad(2.0)
    # one side alone moves only that side
    dl = lid_displacement(generic_model.V, rigs, {"l": 1.0})
    assert np.all(generic_model.V[np.any(dl != 0, axis=1), 0] > 0)


def test_lip_protrusion_is_the_forward_shift_of_the_midline():
    V = np.zeros((3, 3))
    X = V + [0.0, 0.0, 2.0]
    X[2] = 0.0
    assert lip_protrusion(V, X, {"51": 0, "57": 1}) == 2.0
    assert lip_protrusion(V, X, {}) == 0.0


@pytest.mark.slow
def test_blink_closes_on_the_sample_fit():
    """The lids of a fitted head (the sample rig's, RBF-warped from the card) close as the card's
    do: the corner reach and the sliver hinges keep the fold guard from holding them open."""
    from tests.support.sample_run import sample_run

    from workbench.expression.pose import ExpressionRig
    from workbench.expression.presets import load_presets
    from workbench.stages import fit as fit_stage

    model = fit_stage.load(sample_run() / "fit")
    rig = ExpressionRig(model)
    X = rig.pose(load_presets()["blink"]).X
    g = lid_gaps(X, rig.F, model.regions["eyeballs"], model.landmarks, V_ref=rig.V)
    assert max(g.values()) < 0.5, g

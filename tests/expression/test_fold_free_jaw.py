"""The rig poses with jaw weights its turn alone cannot fold (pose.fold_free_jaw)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from workbench.expression.pose import ExpressionRig, fold_free_jaw
from workbench.generic.jaw import jaw_fold_counts


def test_a_fold_free_card_is_kept_as_it_is(generic_model):
    assert sum(jaw_fold_counts(generic_model.V, generic_model.F, generic_model.jaw_weights, generic_model.jaw_axis).values()) == 0
    assert fold_free_jaw(generic_model) is generic_model


def test_weights_that_fold_are_evened_out_and_the_rig_poses_with_them(generic_model):
    m = generic_model
    w = np.array(m.jaw_weights, dtype=np.float64)
    chin = m.landmarks["8"]
    ring = np.unique(m.F[(m.F == chin).any(axis=1)])
    w[chin] = 0.0  # one chin vertex left behind by a jaw that carries its neighbours
    assert (w[ring[ring != chin]] == 1.0).all()
    broken = replace(m, jaw_weights=w)
    assert jaw_fold_counts(m.V, m.F, w, m.jaw_axis)["10"] > 0

    fixed = fold_free_jaw(broken)
    assert all(v == 0 for v in jaw_fold_counts(m.V, m.F, fixed.jaw_weights, m.jaw_axis).values())
    changed = np.flatnonzero(fixed.jaw_weights != w)
    assert chin in changed and len(changed) < 200  # a local repair, not a new weight map
    rig = ExpressionRig(broken)
    np.testing.assert_array_equal(rig.model.jaw_weights, fixed.jaw_weights)

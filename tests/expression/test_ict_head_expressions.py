"""Expressions on a head nobody here made: the ICT-FaceKit face with hand-placed muscles (see tests/expression/ict_head.py)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.expression.ict_head import ict_head
from workbench.expression.pose import ExpressionRig, RigOptions, SpringSettings, inverted_triangles
from workbench.expression.presets import Expression


def test_springs_cut_lip_corner_strain_on_the_ict_face():
    # ICT's lip corners are a crease of sliver triangles: relaxed, some of them turn over, and the
    # fold guard then holds the corner back. The springs alone are measured with the guard off.
    rig = ExpressionRig(ict_head(hard=False), options=RigOptions(springs=SpringSettings(fold_guard=False, ke_tol=1e-4)))
    jaw = Expression("jaw20", {}, 20.0)
    without = np.percentile(rig.lip_corner_strain(rig.pose(jaw, springs=False).X), 95)
    posed = rig.pose(jaw)
    assert posed.relaxation.converged
    assert without > 1.0  # ICT's jawOpen moves the lower lip alone: the corners tear open
    assert np.percentile(rig.lip_corner_strain(posed.X), 95) <= 0.5 * without


@pytest.mark.slow
def test_hand_placed_muscles_fold_nothing_on_the_ict_face():
    rig = ExpressionRig(ict_head(hard=False))
    for acts in ({"zygomatic_major": 0.8}, {"frontalis_inner": 1.0, "frontalis_outer": 1.0},
                 {"depressor_anguli_oris": 1.0}, {"orbicularis_oris": 0.9}):
        posed = rig.pose(Expression("e", acts))
        assert np.abs(posed.X - rig.V).max() > 2.0
        assert inverted_triangles(rig.V, posed.X, rig.F) == 0, acts

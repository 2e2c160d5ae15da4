"""The generic head's jaw weights: the jaw rotation alone folds no skin and opens the mouth.

The weights are recomputed from the shipped head's geometry and landmarks with
``rigging.jaw_weights`` (what the builder does), so the test follows the shape the head has.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.generic.jaw import jaw_displacement, jaw_fold_counts
from workbench.generic.model import default_card_path, load_model
from workbench.generic.rigging import even_out_folds, jaw_opening_angle, jaw_weights, mouth_line_depth, mouth_line_height


@pytest.fixture(scope="module")
def head():
    model = load_model(default_card_path())
    L = {k: model.V[i] for k, i in model.landmarks.items()}
    eyes = model.regions["eyeballs"]
    skin_F = model.F[~np.isin(model.F, eyes).any(axis=1)]
    w = jaw_weights(model.V, L, model.jaw_axis, F=skin_F)  # as the builder computes them
    w[eyes] = 0.0
    return model, L, w.astype(np.float32).astype(np.float64)


def test_jaw_rotation_alone_folds_no_triangle(head):
    model, L, w = head
    counts = jaw_fold_counts(model.V, model.F, w, model.jaw_axis, (5.0, 10.0, 15.0, 20.0))
    assert counts == {"5": 0, "10": 0, "15": 0, "20": 0}
    # a weight that drops to 0 within 10 mm under the chin folds hundreds: the check can fail
    steep = (jaw_opening_angle(model.V, L, model.jaw_axis) > 0) & (model.V[:, 1] > L["8"][1] - 10.0)
    assert jaw_fold_counts(model.V, model.F, steep.astype(float), model.jaw_axis, (20.0,))["20"] > 100


def test_lower_lip_turns_with_the_jaw_upper_lip_stays(head):
    model, L, w = head
    lm, V = model.landmarks, model.V
    angle = 20.0
    d = np.linalg.norm(jaw_displacement(V, w, model.jaw_axis, angle), axis=1)
    a0, a1 = model.jaw_axis
    k = (a1 - a0) / np.linalg.norm(a1 - a0)
    for name in ("8", "57", "66", "56", "58"):  # chin and lower lip: the full turn, chord 2 r sin(angle / 2)
        p = V[lm[name]] - a0
        r = np.linalg.norm(p - (p @ k) * k)
        assert w[lm[name]] == 1.0
        assert d[lm[name]] == pytest.approx(2.0 * r * np.sin(np.radians(angle) / 2.0), rel=1e-6)
        assert d[lm[name]] > 30.0
    for name in ("51", "62", "50", "52", "33", "30", "27", "36", "45"):  # upper lip, nose, eyes stay
        assert d[lm[name]] == 0.0, name
    # the mouth corners turn part of the way (they stretch between the lips)
    for name in ("48", "54"):
        assert 0.3 < w[lm[name]] < 1.0


def test_weights_vanish_above_the_mouth_line_and_behind_the_joints(head):
    model, L, w = head
    V = model.V
    assert w.min() >= 0.0 and w.max() <= 1.0
    h = mouth_line_height(V, L)
    between_corners = np.abs(V[:, 0]) < abs(L["54"][0] - L["48"][0]) / 2.0
    outside = mouth_line_depth(V, L) < 5.0  # not in the mouth cavity (its roof turns part of the way)
    assert np.all(w[between_corners & outside & (h > 9.0)] == 0.0)  # upper lip, nose, face above the mouth
    assert np.all(w[V[:, 1] > model.jaw_axis[:, 1].max()] == 0.0)  # skull above the joints
    assert np.all(w[V[:, 2] < model.jaw_axis[:, 2].min() - 5.0] == 0.0)  # back of the head and neck
    assert np.count_nonzero(w == 1.0) > 1000  # the chin, lower lip and jaw


def test_even_out_folds_makes_a_folding_sliver_rigid():
    # a strip of two triangles under the chin, the far one a sliver across a weight step
    axis = np.array([[-50.0, 0.0, 0.0], [50.0, 0.0, 0.0]])
    V = np.array([[0.0, -100.0, 60.0], [10.0, -100.0, 60.0], [5.0, -100.0, 50.0], [5.0, -100.0, 49.8]])
    F = np.array([[0, 2, 1], [1, 2, 3]])
    w = np.array([1.0, 1.0, 1.0, 0.0])
    assert jaw_fold_counts(V, F, w, axis, (10.0,))["10"] >= 1
    fixed = even_out_folds(V, F, w, axis)
    assert jaw_fold_counts(V, F, fixed, axis, (5.0, 10.0, 15.0, 20.0, 25.0)) == {"5": 0, "10": 0, "15": 0, "20": 0, "25": 0}
    assert np.all((fixed >= 0.0) & (fixed <= 1.0)) and fixed[0] == 1.0

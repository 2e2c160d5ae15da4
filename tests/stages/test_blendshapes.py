"""The blendshapes stage on the sample fit: ARKit's 52 shapes behave as their names say."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.support.sample_run import sample_run
from workbench.expression import arkit
from workbench.expression.pose import inverted_triangles
from workbench.stages import blendshapes, fit


@pytest.fixture(scope="module")
def run():
    return sample_run()


@pytest.fixture(scope="module")
def figures(run):
    return json.loads((run / "metrics.json").read_text())["blendshapes"]


def test_every_shape_is_baked_and_none_inverts_a_triangle_at_weight_1(run, figures):
    shapes = blendshapes.load(run / "blendshapes")
    head = fit.load(run / "fit")
    assert shapes.names == arkit.NAMES and shapes.D.shape == (52, len(head.V), 3)
    np.testing.assert_array_equal(shapes.V, head.V)
    moved = np.linalg.norm(shapes.D, axis=2).max(axis=1)
    assert np.all(moved[[arkit.NAMES.index(n) for n in arkit.NAMES if n != "tongueOut"]] > 1.0)  # each does something
    for n, d in zip(shapes.names, shapes.D):
        assert inverted_triangles(head.V, head.V + d, head.F) == 0, n
    assert figures["inverted_triangles_max"] == 0 and figures["shapes"] == 52


def test_one_sided_shapes_move_their_side_and_pairs_mirror(figures):
    share = {k: v for k, v in figures["other_side_share"].items() if k != "max"}
    assert len(share) == 36 and max(share.values()) < 0.10, share  # the other side moves < 10 % of the largest displacement
    assert figures["mirror_err_mm"]["max"] <= 0.5, figures["mirror_err_mm"]  # p95 of the vertex-wise difference


def test_blink_closes_the_lids_jaw_opens_by_its_angle_and_mouth_close_keeps_lips_together(figures):
    assert figures["blink_lid_gap_mm"]["left"] <= 0.5 and figures["blink_lid_gap_mm"]["right"] <= 0.5
    assert figures["jaw_open_deg"] == pytest.approx(arkit.load_table()["jawOpen"].jaw_deg, abs=0.5)
    assert figures["mouth_close_gap_mm"] <= figures["rest_lip_gap_mm"] + 1.0


def test_shapes_add_linearly(run):
    shapes = blendshapes.load(run / "blendshapes")
    w = np.zeros(52)
    w[arkit.NAMES.index("jawOpen")], w[arkit.NAMES.index("mouthSmileLeft")] = 0.5, 1.0
    np.testing.assert_allclose(shapes.evaluate(w), shapes.V + 0.5 * shapes.D[17] + shapes.D[arkit.NAMES.index("mouthSmileLeft")], atol=1e-9)

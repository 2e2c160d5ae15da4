"""The parametric builder: identities vary, subjects get their own topology, landmarks follow."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.core.rayscene import RayScene
from workbench.generic.builder import build_head
from workbench.generic.shape import HeadParams, random_subject
from workbench.landmarks.scheme import NAMES


def test_random_subjects_are_seeded_and_varied():
    a, b = random_subject(1), random_subject(2)
    assert a == random_subject(1) and a != b
    assert len(HeadParams().to_dict()) >= 10
    vals = np.array([list(random_subject(s).to_dict().values()) for s in range(20)])
    assert np.all(vals.std(axis=0) > 0.01) and np.all(np.abs(vals - 1) < 0.6)


@pytest.fixture(scope="module")
def subject():
    return build_head(random_subject(7), resolution_mm=2.0, n_vertices=9000)


def test_subject_landmarks_lie_on_its_surface(subject):
    assert set(subject.landmark_points) == set(NAMES)
    P = np.stack([subject.landmark_points[n] for n in NAMES])
    assert RayScene(subject.V, subject.F).distance(P).max() < 0.05
    # the landmark vertices are the landmark points
    np.testing.assert_allclose(subject.V[[subject.landmarks[n] for n in NAMES]], P)


def test_identity_parameters_change_the_shape(subject):
    from workbench.generic.features import surface_landmarks
    from workbench.generic.shape import anatomy

    wide = surface_landmarks(anatomy(HeadParams(mouth_width=1.15, nose_projection=1.15, head_width=1.08)))
    base = surface_landmarks(anatomy(HeadParams()))
    d = lambda L, a, b: np.linalg.norm(L[a] - L[b])  # noqa: E731
    assert d(wide, "48", "54") > d(base, "48", "54") + 2.5
    assert wide["30"][2] > base["30"][2] + 2.5
    assert d(wide, "ear_l_tragus", "ear_r_tragus") > d(base, "ear_l_tragus", "ear_r_tragus") + 8.0
    assert d(wide, "36", "45") == pytest.approx(d(base, "36", "45"), abs=3.0)

def test_subjects_get_another_tessellation_than_the_generic_head(subject):
    from workbench.generic.builder import GENERIC_TESSELLATION, SUBJECT_TESSELLATION
    from workbench.generic.model import default_card_path, load_model

    assert SUBJECT_TESSELLATION["resolution_mm"] != GENERIC_TESSELLATION["resolution_mm"]
    assert SUBJECT_TESSELLATION["n_vertices"] != GENERIC_TESSELLATION["n_vertices"]
    assert len(subject.V) != len(load_model(default_card_path()).V)


@pytest.mark.slow
def test_rebuilding_the_shipped_head_reproduces_the_committed_files(tmp_path):
    """``python -m workbench.generic.builder`` regenerates the committed card, PLY and NPZ (~50 s).

    Byte-identical on the machine that built them; on any CPU within tests/support/regen.py's tolerances
    (card numbers to 1e-5 mm, vertices and UVs to 1e-4, faces, regions and landmark indices equal):
    a builder change that forgets to regenerate the shipped head fails here.
    """
    from tests.support.regen import compare_trees

    from workbench.generic.builder import main
    from workbench.generic.model import default_card_path

    main(["--out", str(tmp_path)])
    problems = compare_trees(tmp_path, default_card_path().parent)
    assert not problems, "\n".join(problems[:20])

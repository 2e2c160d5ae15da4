"""generic.skin: the skin leaves out the interior regions (teeth too; the slit but for the refinement); the inner face is skin near the landmarks."""

from types import SimpleNamespace

import numpy as np

from workbench.generic.skin import INTERIOR_REGIONS, MOVED_WITH_SKIN, inner_face, near_landmarks, skin_mask


def _model():
    V = np.array([[0.0, 0, 0], [10, 0, 0], [40, 0, 0], [0, 5, 0], [0, -5, 0], [3, 3, 0]])
    return SimpleNamespace(V=V, landmarks={"30": 0, "8": 2}, regions={"teeth": [3], "eyeballs": [4]})


def test_interior_regions_include_teeth():
    assert set(INTERIOR_REGIONS) == {"eyeballs", "mouth_cavity", "mouth_slit", "teeth", "eye_sockets"}
    assert skin_mask(_model()).tolist() == [True, True, True, False, False, True]


def test_regions_kept_as_skin_are_skin():
    m = _model()
    m.regions["mouth_slit"] = [5]
    assert skin_mask(m).tolist() == [True, True, True, False, False, False]
    assert skin_mask(m, MOVED_WITH_SKIN).tolist() == [True, True, True, False, False, True]


def test_inner_face_is_skin_within_the_radius_of_present_landmarks():
    m = _model()
    assert near_landmarks(m.V, m.V[[0]], 10.0).tolist() == [True, True, False, True, True, True]
    assert inner_face(m, 10.0, names=["30", "no_such_name"]).tolist() == [True, True, False, False, False, True]
    assert not inner_face(m, 10.0, names=["no_such_name"]).any()

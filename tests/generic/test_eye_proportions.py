"""Eye proportions from the landmarks: known synthetic eyes, invariances, and the shipped card."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.generic.anthropometry import eye_proportions, eyeball_centres
from workbench.generic.model import default_card_path, load_model
from workbench.landmarks.scheme import IBUG68


def synthetic_eyes(en=32.0, fissure=30.0, tilt_deg=5.0, offset=1.0, r=12.0):
    """(68, 3) landmarks (only 36-47 meaningful) and (2, 3) eyeball centres of a known pair of eyes."""
    L = np.zeros((68, 3))
    t = np.radians(tilt_deg)
    d = fissure * np.array([np.cos(t), np.sin(t)])  # medial -> lateral of the left eye
    centres = []
    for side, (med, lat, up, dn) in ((-1, (39, 36, (38, 37), (40, 41))), (1, (42, 45, (43, 44), (47, 46)))):
        m = np.array([side * en / 2, 0.0])
        l = m + d * [side, 1]
        L[med, :2], L[lat, :2] = m, l
        for k, f in enumerate((1 / 3, 2 / 3)):
            p = m + f * (l - m)
            L[up[k], :2], L[dn[k], :2] = p + [0, 5.0], p - [0, 3.0]
        c = L[[med, lat, *up, *dn]].mean(axis=0)
        centres.append(c - [side * offset, 0.0, r])
    L[36:48, 2] = 80.0
    return L, np.array(centres)


def test_known_eyes_are_measured():
    L, c = synthetic_eyes()
    e = eye_proportions(L, c)
    t = np.radians(5.0)
    assert e["intercanthal_mm"] == pytest.approx(32.0)
    assert e["fissure_mm"] == pytest.approx(30.0)
    assert e["biocular_mm"] == pytest.approx(np.hypot(32.0 + 2 * 30.0 * np.cos(t), 0.0))
    assert e["canthal_tilt_deg"] == pytest.approx(5.0)
    assert e["fissure_offset_mm"] == pytest.approx(1.0)
    down = eye_proportions(*synthetic_eyes(tilt_deg=-6.0, offset=-2.0))
    assert down["canthal_tilt_deg"] == pytest.approx(-6.0) and down["fissure_offset_mm"] == pytest.approx(-2.0)
    assert "fissure_offset_mm" not in eye_proportions(L)


def test_proportions_move_with_the_head():
    L, c = synthetic_eyes(tilt_deg=3.0)
    e = eye_proportions(L, c)
    shift = np.array([4.0, -7.0, 2.0])
    moved = eye_proportions(2.0 * L + shift, 2.0 * c + shift)
    for k in ("intercanthal_mm", "biocular_mm", "fissure_mm", "fissure_offset_mm"):
        assert moved[k] == pytest.approx(2.0 * e[k])
    assert moved["canthal_tilt_deg"] == pytest.approx(e["canthal_tilt_deg"])


def test_the_cards_eyes_have_adult_proportions():
    """Farkas (1994) adult ranges: en-en 32-36, ex-ex 87-91 mm, lateral canthus 3-5 deg higher, and
    set back from the medial one (it lies on the eyeball's side, the medial one in front of it)."""
    model = load_model(default_card_path())
    c = eyeball_centres(model.V, model.regions["eyeballs"])
    L = model.landmark_positions(list(IBUG68))[1]
    e = eye_proportions(L, c)
    assert 32.0 <= e["intercanthal_mm"] <= 36.0
    assert 87.0 <= e["biocular_mm"] <= 91.0
    assert 3.0 <= e["canthal_tilt_deg"] <= 5.0
    assert abs(e["fissure_offset_mm"]) < 2.0
    for medial, lateral in ((39, 36), (42, 45)):
        assert L[medial, 2] - L[lateral, 2] > 2.0

"""The procedural skin: features where the landmarks say, texture everywhere, deterministic."""

import numpy as np

from workbench.synth.albedo import SkinParams, random_skin, skin_albedo
from workbench.synth.toyhead import toy_head


def _head():
    V, F, L = toy_head(resolution=30)
    return V, L


def test_features_follow_landmarks():
    V, L = _head()
    alb = skin_albedo(L, SkinParams(tone=0.3, hair=None, seed=1))
    lips = alb(np.array([0.5 * (L["51"] + L["62"])]))[0]  # upper lip, between outer and inner contour
    cheek = alb(np.array([0.5 * (L["3"] + L["31"])]))[0]
    brow = alb(np.array([L["19"] - [0, 2.0, 0]]))[0]  # just below the upper edge
    forehead = alb(np.array([L["19"] + [0, 15.0, 0]]))[0]
    sclera = alb(np.array([0.5 * (L["37"] + L["41"])]))[0]  # in the eye opening, beside the iris
    pupil = alb(np.array([np.mean([L[str(i)] for i in range(36, 42)], axis=0)]))[0]
    assert lips[0] / lips[1] > 1.15 * cheek[0] / cheek[1]  # redder
    assert brow.sum() < 0.7 * forehead.sum()  # darker
    assert sclera.min() > 0.6 and pupil.max() < 0.15


def test_noise_is_band_limited_and_low_amplitude():
    V, L = _head()
    alb = skin_albedo(L, SkinParams(tone=0.3, hair=None, seed=2, noise=0.06))
    x = np.linspace(-10, 10, 400)
    P = np.column_stack([x, np.full_like(x, 60.0), np.full_like(x, 60.0)])  # forehead-ish line
    c = alb(P)
    assert 0.002 < c[:, 0].std() < 0.05  # texture, but subtle
    step = np.abs(np.diff(c[:, 0])).max()
    assert step < 0.01  # 0.05 mm apart: smooth, not white noise


def test_deterministic_and_seeded():
    V, L = _head()
    a = skin_albedo(L, random_skin(3))(V)
    b = skin_albedo(L, random_skin(3))(V)
    c = skin_albedo(L, random_skin(4))(V)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() <= 1 and a.shape == V.shape


def test_tone_darkens_skin_and_missing_landmarks_are_fine():
    V, L = _head()
    light = skin_albedo(L, SkinParams(tone=0.0, hair=None))(V).mean()
    dark = skin_albedo(L, SkinParams(tone=1.0, hair=None))(V).mean()
    assert dark < 0.7 * light
    only_nose = {k: L[k] for k in ("30", "33")}
    out = skin_albedo(only_nose)(V)
    assert np.isfinite(out).all()

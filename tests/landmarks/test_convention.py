"""The detector-to-card landmark convention: offsets that rotate with the head, moved observations
that triangulate to the moved points, a shipped file in sync with the card, brows under their landmarks."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.synth.three_views import three_cameras

from workbench.core.similarity import Similarity
from workbench.landmarks import convention
from workbench.landmarks.autodetect import DetectedViews, grouped_stats, kept_points, mapped_observations
from workbench.landmarks.consistency import check_views
from workbench.landmarks.scheme import IBUG68
from workbench.reconstruct.triangulate import triangulate


def _card():
    from workbench.generic.model import default_card_path, load_model

    return load_model(default_card_path()).landmark_positions(list(IBUG68))[1]


def _head(C, offset, seed):
    """A posed, scaled, slightly reshaped head: true landmarks L and what a detector with ``offset`` sees."""
    rng = np.random.default_rng(seed)
    S = Similarity(rng.uniform(0.9, 1.1), Rotation.from_rotvec(rng.normal(0, 0.3, 3)).as_matrix(), rng.normal(0, 50, 3))
    L = S.inverse()(C + rng.normal(0, 2.0, C.shape))  # head frame -> world
    X = L - (offset @ S.R) / S.scale  # the detector's convention, in the world
    return L, X


def test_offsets_derived_on_some_heads_map_another_posed_head():
    C = _card()
    offset = np.random.default_rng(9).normal(0, 4.0, C.shape)  # mm, card frame
    per_head = []
    for s in range(4):
        L, X = _head(C, offset, s)
        per_head.append(convention.head_offsets(X, L, C))
    o, spread = convention.combine(np.array(per_head))
    assert np.median(np.linalg.norm(o - offset, axis=1)) < 0.5 and np.median(spread) < 0.5
    conv = convention.Convention(list(IBUG68), o, spread, C, {})
    L, X = _head(C, offset, 17)  # a held-out head in another pose and size
    raw, mapped = np.linalg.norm(X - L, axis=1), np.linalg.norm(convention.to_scheme(X, conv) - L, axis=1)
    assert np.median(mapped) < 0.15 * np.median(raw)
    X[5] = np.nan  # a missing point stays missing and does not break the alignment
    assert np.isnan(convention.to_scheme(X, conv)[5]).all()


def test_moved_observations_triangulate_to_the_moved_points():
    cams = three_cameras()
    rng = np.random.default_rng(1)
    X = rng.normal(0, 40, (68, 3))
    obs = np.stack([c.project(X)[0] for c in cams]) + rng.normal(0, 0.3, (3, 68, 2))
    chk = check_views(cams, obs, np.full(3, 3.0))
    dv = DetectedViews(list(IBUG68), [None] * 3, obs, chk)
    Xm = chk.X + rng.normal(0, 3.0, (68, 3))
    moved = mapped_observations(dv, cams, Xm)
    tri = triangulate(cams, np.where(chk.inlier[:, :, None], moved, np.nan))
    assert np.nanmax(np.linalg.norm(tri.X - Xm, axis=1)) < 0.05
    r_before = np.linalg.norm(obs - np.stack([c.project(chk.X)[0] for c in cams]), axis=2)
    r_after = np.linalg.norm(moved - np.stack([c.project(Xm)[0] for c in cams]), axis=2)
    assert np.allclose(r_before, r_after, atol=1e-6)  # each view keeps its residual
    keep = np.ones(68, bool)
    keep[3] = False
    assert "3" not in kept_points(dv, 0, moved, keep) and len(kept_points(dv, 0, moved, keep)) == int(chk.inlier[0].sum()) - 1


def test_shipped_convention_is_derived_on_the_projects_heads_and_matches_the_card():
    conv = convention.load("dlib")
    assert conv is not None and conv.names == list(IBUG68)
    assert np.allclose(conv.reference, _card(), atol=1e-3)  # regenerate the file when the card changes
    assert "ICT" not in " ".join(conv.meta["derived_on"]) and "built subject 1" not in conv.meta["derived_on"]
    assert np.all(np.isfinite(conv.offsets)) and np.all(conv.spread >= 0)
    # jaw contour points follow the silhouette: their offsets and spreads are the largest
    jaw, inner = np.arange(17), np.arange(27, 68)
    assert np.median(conv.spread[jaw]) > np.median(conv.spread[inner])
    s = convention.landmark_sigma(conv.spread, np.where(np.arange(68) == 0, 0.0, 0.9))
    assert s[0] > s[1:].max() and np.all(s > 0)  # no confidence: the largest sigma


def test_grouped_stats_names_the_groups():
    e = np.arange(68, dtype=float)
    g = grouped_stats(e, list(IBUG68))
    assert set(g["groups"]) == {"jaw", "brows", "nose", "eyes", "lips"}
    assert g["groups"]["jaw"]["max"] == 16.0 and g["groups"]["lips"]["median"] == 57.5


def test_brows_hang_below_their_landmarks():
    from workbench.synth.albedo import SkinParams, skin_albedo
    from workbench.synth.toyhead import toy_head

    _, _, L = toy_head(resolution=30)
    alb = skin_albedo(L, SkinParams(tone=0.3, hair=None, seed=1))
    for n in ("19", "24"):
        above, below = alb(np.array([L[n] + [0, 1.5, 0], L[n] - [0, 2.0, 0]]))
        assert below.sum() < 0.7 * above.sum(), n  # iBUG marks the upper edge: brow below, skin above


def test_combine_gives_a_landmark_seen_on_no_head_a_finite_conservative_entry():
    rng = np.random.default_rng(3)
    per_head = rng.normal(0.0, 1.0, (5, 4, 3)) + np.array([1.0, 2.0, 3.0])
    per_head[:, 2] = np.nan          # never detected
    per_head[1, 0] = np.nan          # missed on one head only
    o, spread = convention.combine(per_head)
    assert np.isfinite(o).all() and np.isfinite(spread).all()
    np.testing.assert_array_equal(o[2], 0.0)
    assert spread[2] == spread[[0, 1, 3]].max()
    np.testing.assert_allclose(o[0], np.median(per_head[[0, 2, 3, 4], 0], axis=0))
    np.testing.assert_allclose(o[1], np.median(per_head[:, 1], axis=0))


REGEN_TOL_MM = 0.05
"""Tolerance of a regenerated derivation sample: another CPU renders a few pixels one grey level
apart, which moves a detected point by a small fraction of a pixel (0.3 mm/px at 1 m); a change of
the head builder, the renderer or the detector moves samples by more (a builder change that moves a
landmark by a millimetre moves its offset by about as much)."""


def test_shipped_convention_is_the_median_of_its_samples():
    conv = convention.load("dlib")
    labels, samples = convention.load_samples(convention.DATA_DIR / "dlib.json")
    heads = ["generic", *(f"subject_{s}" for s in convention.DERIVATION_SEEDS)]
    assert labels == [f"{h}/{c}" for h in heads for c in convention.CAMERA_DRAWS]
    o, spread = convention.combine(samples)
    np.testing.assert_allclose(conv.offsets, o, atol=1.5e-4)  # both rounded to 1e-4 mm
    np.testing.assert_allclose(conv.spread, spread, atol=1.5e-4)


@pytest.mark.slow
def test_shipped_convention_samples_regenerate(tmp_path):
    """Two of the derivation's samples, regenerated (the generic head and built subject 2, each
    seen by the sample rig's camera draw): they match the shipped samples within REGEN_TOL_MM (at most
    two landmarks of 68 may be kept or dropped otherwise by the multi-view check, a threshold that a
    point on its edge may cross on another CPU), and
    the shipped offsets are their median (above), so a change to the generic-head builder, the
    synthetic renderer or the detector that forgets ``python -m workbench.synth.convention``
    fails here."""
    pytest.importorskip("dlib", reason="the 'detect' extra is not installed (pip install '.[detect]')")
    labels, samples = convention.load_samples(convention.DATA_DIR / "dlib.json")
    from workbench.synth.convention import derive_samples  # needs dlib

    new_labels, new = derive_samples(("generic", "subject_2"), camera_seeds=(0,), log=lambda *_: None)
    for label, row in zip(new_labels, new):
        old = samples[labels.index(label)]
        both = np.isfinite(row).all(axis=1) & np.isfinite(old).all(axis=1)
        flips = int(np.sum(np.isfinite(row).all(axis=1) != np.isfinite(old).all(axis=1)))
        assert flips <= 2, f"{label}: {flips} landmarks kept or dropped otherwise than in the shipped sample"
        err = np.abs(row[both] - old[both]).max()
        assert err <= REGEN_TOL_MM, f"{label}: a sample moved by {err:.3f} mm: regenerate the convention"

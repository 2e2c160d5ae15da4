"""From the detector's landmark convention to the project's: a per-landmark 3D offset in the head frame.

A detector's point n and a model's landmark vertex n are both "iBUG-68 point n", but drawn by
different hands: the 300-W annotators (whose images trained the dlib predictor) put the lip
corners, the nose bridge and the jaw contour a few mm away from where the generic-head builder
puts its landmark vertices (:mod:`workbench.generic.features`), and the jaw points (0-16) follow
the face's silhouette, which a frontal-ish camera sees in front of the true jaw line. Most of
that is the same on every head, so it is removed as a fixed offset per landmark.

Derivation (:func:`derive_offsets`, ``python -m workbench.landmarks.convention``), on the
PROJECT'S OWN heads only: the shipped generic head and built subjects 2-9 of the generic-head
builder (``workbench synth --subject-seed N``; seed 1, the sample rig, is held out), each
rendered with the procedural skin by the synthetic rig's three cameras (three camera draws per
head: 27 samples; with far fewer, the median offset of a jaw point the check keeps on only
some heads is not stable between derivations), detected and checked across views (:mod:`workbench.landmarks.consistency`). Per head the
consistent 3D points ``X`` are aligned to the generic card's landmark positions ``C`` by an
Umeyama similarity ``S = (s, R, t)`` (:func:`workbench.fit.align.umeyama`, weighted by the
multi-view confidences; the check uses the card's landmarks as its shape prior) and the offset to the
true landmarks ``L`` is taken in the card frame: ``o_n = s R (L_n - X_n)``. The shipped offset is
the per-landmark median over the heads, its ``spread_mm`` the median distance of the heads'
offsets from it. The ICT-FaceKit heads (third-party, ``../shared/assets``) are never used: they
are the held-out test (benchmarks/bench_detect.py).

Use (:func:`to_scheme`): align the detected set to ``C`` the same way and add ``R^T o_n / s``.
The data file (``workbench/data/landmark_conventions/dlib.json``) records what it was derived on
and the command that regenerates it. Choices (ours): the median (robust to a head on which the
detector slipped), the offset in the card frame (so it rotates and scales with the head), jaw
points included (their offset depends on the camera layout: derived for the synthetic rig's
+-30 deg arc).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.fit.align import Similarity, umeyama

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "landmark_conventions"
FORMAT = "workbench-landmark-convention/1"
DERIVATION_SEEDS = (2, 3, 4, 5, 6, 7, 8, 9)
"""Built subjects the offsets are derived on (with the generic head); seed 1 (the sample rig) is held out."""
CAMERA_DRAWS = (0, 1, 2)
"""Camera draws of the synthetic rig each derivation head is rendered with (0 = the sample rig's layout)."""


@dataclass(frozen=True)
class Convention:
    """Per-landmark offsets from a detector's convention to the card's landmarks.

    Attributes
    ----------
    names : N landmark names.  offsets : (N, 3) mm, card frame.  spread : (N,) mm, how much the
    offset varied over the derivation heads.  reference : (N, 3) mm, the card's landmark
    positions the detected sets are aligned to.  meta : what it was derived on, and how.
    """

    names: list[str]
    offsets: np.ndarray
    spread: np.ndarray
    reference: np.ndarray
    meta: dict


def align(X: np.ndarray, reference: np.ndarray, weights: np.ndarray | None = None) -> Similarity:
    """Similarity taking the detected (N, 3) points onto the (N, 3) reference over the rows finite in both."""
    ok = np.all(np.isfinite(X), axis=1) & np.all(np.isfinite(reference), axis=1)
    w = None if weights is None else np.asarray(weights, dtype=np.float64)[ok]
    return umeyama(X[ok], reference[ok], w, source="landmark convention")


def head_offsets(X: np.ndarray, truth: np.ndarray, reference: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) offsets ``s R (L - X)`` of one head in the card frame (NaN where X is missing), mm.

    ``weights`` (N,): optional weights of the alignment (use the same as :func:`to_scheme` will).
    """
    S = align(X, reference, weights)
    return S.scale * ((truth - X) @ S.R.T)


def combine(per_head: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Median offset (N, 3) and spread (N,) (median distance of the heads' offsets from it) of (H, N, 3) offsets.

    A landmark the detector found on no head (every row NaN) has no measured offset: it gets a zero
    offset and the largest spread of the others (its uncertainty is at least theirs), so the file
    stays finite (valid JSON) and the fit's weights treat it as the least certain point.
    """
    per_head = np.asarray(per_head, dtype=np.float64)
    seen = np.isfinite(per_head).all(axis=2).any(axis=0)
    o = np.zeros(per_head.shape[1:])
    spread = np.zeros(per_head.shape[1])
    if seen.any():
        o[seen] = np.nanmedian(per_head[:, seen], axis=0)
        spread[seen] = np.nanmedian(np.linalg.norm(per_head[:, seen] - o[None, seen], axis=2), axis=0)
        spread[~seen] = spread[seen].max()
    return o, spread


def detector_reference(conv: Convention | None, reference: np.ndarray) -> np.ndarray:
    """(N, 3) where the detector's points lie on the card, ``C_n - o_n`` (no convention: ``C_n``), mm.

    ``S(X_n) = C_n - o_n`` for the similarity S of :func:`head_offsets`; the multi-view check's
    shape prior (:func:`workbench.landmarks.autodetect.detect_views`).
    """
    return np.asarray(reference, dtype=np.float64) - (0.0 if conv is None else conv.offsets)


def alignment_weights(confidence: np.ndarray) -> np.ndarray:
    """(N,) weights of the detected-to-card alignment: the multi-view confidence (1 where it is 0: unused rows)."""
    c = np.nan_to_num(np.asarray(confidence, dtype=np.float64))
    return np.where(c > 0, c, 1.0)


def to_scheme(X: np.ndarray, conv: Convention, weights: np.ndarray | None = None) -> np.ndarray:
    """The detected (N, 3) points (rows in ``conv.names`` order, NaN = missing) moved to the card's convention, mm.

    ``weights`` (N,): optional weights of the alignment (e.g. the consistency confidences).
    """
    S = align(X, conv.reference, weights)
    return X + np.nan_to_num(conv.offsets @ S.R) / S.scale


def landmark_sigma(spread: np.ndarray, confidence: np.ndarray, floor_mm: float = 1.0, min_confidence: float = 0.1) -> np.ndarray:
    """(N,) positional uncertainty of mapped landmarks, mm: ``sqrt(spread^2 + floor^2) / max(confidence, min)``.

    ``spread`` (N,) mm: how much the convention offset varies between heads (:func:`combine`);
    ``confidence`` (N,) in [0, 1]: the multi-view agreement
    (:class:`~workbench.landmarks.consistency.ViewCheck`). For the fit's per-landmark weights
    ``1 / sigma^2`` (:func:`workbench.fit.model_fit.landmark_weights`).
    """
    s = np.hypot(np.asarray(spread, dtype=np.float64), floor_mm)
    return s / np.maximum(np.nan_to_num(np.asarray(confidence, dtype=np.float64)), min_confidence)


def load(detector: str = "dlib", path: str | Path | None = None) -> Convention | None:
    """The shipped convention of ``detector`` (None when there is no file for it)."""
    p = Path(path) if path is not None else DATA_DIR / f"{detector}.json"
    if not p.is_file():
        return None
    doc = json.loads(p.read_text())
    names = list(doc["offsets_mm"])
    return Convention(names, np.array([doc["offsets_mm"][n] for n in names], dtype=np.float64),
                      np.array([doc["spread_mm"][n] for n in names], dtype=np.float64),
                      np.array([doc["reference_mm"][n] for n in names], dtype=np.float64),
                      {k: v for k, v in doc.items() if k not in ("offsets_mm", "spread_mm", "reference_mm")})


def save(conv: Convention, path: str | Path, samples: tuple[list[str], np.ndarray] | None = None) -> None:
    """Write a convention as stable, rounded JSON (0.1 um), and its derivation samples beside it.

    ``samples``: (labels (H,), offsets (H, N, 3) mm) of :func:`derive_samples`, written to
    :func:`samples_path` so that a test can regenerate some samples and check the shipped file.
    """
    r = lambda a: [round(float(x), 4) for x in a]  # noqa: E731
    doc = {"format": FORMAT, **conv.meta,
           "offsets_mm": {n: r(o) for n, o in zip(conv.names, conv.offsets)},
           "spread_mm": {n: round(float(s), 4) for n, s in zip(conv.names, conv.spread)},
           "reference_mm": {n: r(c) for n, c in zip(conv.names, conv.reference)}}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(doc, indent=1) + "\n")
    if samples is not None:
        labels, per_head = samples
        with open(samples_path(path), "wb") as f:
            np.savez(f, labels=np.array(labels), offsets_mm=np.round(np.asarray(per_head, dtype=np.float64), 4))


def samples_path(path: str | Path) -> Path:
    """Where the derivation samples of the convention file ``path`` are kept (``<stem>_samples.npz``)."""
    p = Path(path)
    return p.with_name(f"{p.stem}_samples.npz")


def load_samples(path: str | Path) -> tuple[list[str], np.ndarray]:
    """The derivation samples saved beside a convention file: labels (H,) and offsets (H, N, 3) mm."""
    with np.load(samples_path(path)) as z:
        return [str(s) for s in z["labels"]], z["offsets_mm"].astype(np.float64)


# ------------------------------------------------------------------------------ derivation
def render_subject(subject, seed: int, supersample: int = 2):
    """The synthetic rig's 3 capture cameras (camera draw ``seed``; 0 = the sample rig's) and their
    :class:`~workbench.render.raycast.Render` of ``subject`` (``.rgb``, ``.mask``), as ``workbench synth`` renders them."""
    from workbench.render.raycast import Scene
    from workbench.synth.cameras import rig_cameras
    from workbench.synth.rig import HEAD_BACKGROUND, head_target

    cams, _ = rig_cameras(3, head_target(subject), np.random.default_rng([seed, 1]))
    scene = Scene([subject.surface()])
    return cams, [scene.render(c, supersample=supersample, background=HEAD_BACKGROUND) for c in cams]


def derive_samples(heads=("generic", *(f"subject_{s}" for s in DERIVATION_SEEDS)), camera_seeds=CAMERA_DRAWS,
                   detector: str = "dlib", log=print) -> tuple[list[str], np.ndarray]:
    """The per-sample offsets (H, N, 3) mm of :func:`head_offsets`, one per head and camera draw.

    ``heads``: "generic" (the shipped generic head) or "subject_<seed>" (a built subject). Labels
    are "<head>/<camera draw>", in the order of the loops (heads outer). The prior of the
    multi-view check is the card alone, so the derivation does not depend on its own result.
    """
    from workbench.generic.model import default_card_path, load_model
    from workbench.landmarks.autodetect import detect_views
    from workbench.landmarks.scheme import IBUG68
    from workbench.synth.subject import built_subject, generic_subject

    names = list(IBUG68)
    _, C = load_model(default_card_path()).landmark_positions(names)
    prior = detector_reference(None, C)
    labels, per_head = [], []
    for head in heads:
        subj = generic_subject(0) if head == "generic" else built_subject(int(head.removeprefix("subject_")))
        L = np.array([subj.landmarks[n] for n in names])
        for cs in camera_seeds:
            cams, renders = render_subject(subj, cs)
            chk = detect_views([r.rgb for r in renders], cams, detector, reference=prior).check
            per_head.append(head_offsets(chk.X, L, C, alignment_weights(chk.confidence)))
            labels.append(f"{head}/{cs}")
            e = np.linalg.norm(chk.X - L, axis=1)
            log(f"{head} cameras {cs}: {int(np.isfinite(e).sum())} points, median error {np.nanmedian(e):.2f} mm")
    return labels, np.array(per_head)


def derive_offsets(seeds=DERIVATION_SEEDS, camera_seeds=CAMERA_DRAWS, detector: str = "dlib", log=print,
                   samples: tuple[list[str], np.ndarray] | None = None) -> Convention:
    """Derive the convention on the generic head and built subjects ``seeds`` (see the module docstring).

    ``samples``: the output of :func:`derive_samples` for these heads, when already computed.
    """
    from workbench.generic.model import default_card_path, load_model
    from workbench.landmarks.scheme import IBUG68

    names = list(IBUG68)
    _, C = load_model(default_card_path()).landmark_positions(names)
    if samples is None:
        samples = derive_samples(("generic", *(f"subject_{s}" for s in seeds)), camera_seeds, detector, log)
    o, spread = combine(samples[1])
    meta = {"detector": detector, "reference": "generic head card landmarks (workbench/data/generic_head)",
            "derived_on": ["generic head"] + [f"built subject {s}" for s in seeds],
            "camera_draws": list(camera_seeds), "views": 3, "image_size": 1024,
            "command": "python -m workbench.landmarks.convention",
            "not_derived_on": "ICT-FaceKit heads (held-out test) and built subject 1 (the sample rig)"}
    return Convention(names, o, spread, C, meta)


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="Derive the detector-to-card landmark offsets on the project's own heads.")
    ap.add_argument("--detector", default="dlib")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    samples = derive_samples(detector=a.detector)
    c = derive_offsets(detector=a.detector, samples=samples)
    save(c, a.out or DATA_DIR / f"{a.detector}.json", samples)
    print(f"median |offset| {np.median(np.linalg.norm(c.offsets, axis=1)):.2f} mm, median spread {np.median(c.spread):.2f} mm")

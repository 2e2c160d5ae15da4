"""Deriving the detector-to-card landmark convention on the project's own synthetic heads.

The method and its choices are :mod:`workbench.landmarks.convention`'s (which applies the shipped
offsets); the derivation renders the generic head and built subjects with the synthetic rig, so it
lives with the synthetic data. ``python -m workbench.synth.convention [--detector dlib] [--out FILE]``
writes ``workbench/data/landmark_conventions/<detector>.json`` and its derivation samples
(``<detector>_samples.npz``) beside it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from workbench.generic.model import default_card_path, load_model
from workbench.landmarks.autodetect import detect_views
from workbench.landmarks.convention import (CAMERA_DRAWS, DATA_DIR, DERIVATION_SEEDS, Convention, alignment_weights, combine,
                                            detector_reference, head_offsets, save)
from workbench.landmarks.scheme import IBUG68
from workbench.render.raycast import Scene
from workbench.synth.cameras import rig_cameras
from workbench.synth.rig import HEAD_BACKGROUND, head_target
from workbench.synth.subject import built_subject, generic_subject


def render_subject(subject, seed: int, supersample: int = 2):
    """The synthetic rig's 3 capture cameras (camera draw ``seed``; 0 = the sample rig's) and their
    :class:`~workbench.render.raycast.Render` of ``subject`` (``.rgb``, ``.mask``), as ``workbench synth`` renders them."""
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
    names = list(IBUG68)
    _, C = load_model(default_card_path()).landmark_positions(names)
    if samples is None:
        samples = derive_samples(("generic", *(f"subject_{s}" for s in seeds)), camera_seeds, detector, log)
    o, spread = combine(samples[1])
    meta = {"detector": detector, "reference": "generic head card landmarks (workbench/data/generic_head)",
            "derived_on": ["generic head"] + [f"built subject {s}" for s in seeds],
            "camera_draws": list(camera_seeds), "views": 3, "image_size": 1024,
            "command": "python -m workbench.synth.convention",
            "not_derived_on": "ICT-FaceKit heads (held-out test) and built subject 1 (the sample rig)"}
    return Convention(names, o, spread, C, meta)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="Derive the detector-to-card landmark offsets on the project's own heads.")
    ap.add_argument("--detector", default="dlib")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    samples = derive_samples(detector=a.detector)
    c = derive_offsets(detector=a.detector, samples=samples)
    save(c, a.out or DATA_DIR / f"{a.detector}.json", samples)
    print(f"median |offset| {np.median(np.linalg.norm(c.offsets, axis=1)):.2f} mm, median spread {np.median(c.spread):.2f} mm")

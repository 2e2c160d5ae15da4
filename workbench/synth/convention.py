"""Deriving the detector-to-card landmark convention on the project's own synthetic heads.

The method and its choices are :mod:`workbench.landmarks.convention`'s (which applies the shipped
offsets); the derivation renders the generic head and built subjects with the synthetic rig, so it
lives with the synthetic data. ``python -m workbench.synth.convention [--detector dlib] [--out FILE]``
writes ``workbench/data/landmark_conventions/<detector>.json``.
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


def derive_offsets(seeds=DERIVATION_SEEDS, camera_seeds=CAMERA_DRAWS, detector: str = "dlib", log=print) -> Convention:
    """Derive the convention on the generic head and built subjects ``seeds`` (see the module docstring)."""
    names = list(IBUG68)
    _, C = load_model(default_card_path()).landmark_positions(names)
    prior = detector_reference(None, C)  # the card alone: the derivation does not depend on its own result
    subjects = [("generic", lambda: generic_subject(0))] + [(f"subject_{s}", lambda s=s: built_subject(s)) for s in seeds]
    per_head = []
    for label, make in subjects:
        subj = make()
        L = np.array([subj.landmarks[n] for n in names])
        for cs in camera_seeds:
            cams, renders = render_subject(subj, cs)
            chk = detect_views([r.rgb for r in renders], cams, detector, reference=prior).check
            X = chk.X
            per_head.append(head_offsets(X, L, C, alignment_weights(chk.confidence)))
            e = np.linalg.norm(X - L, axis=1)
            log(f"{label} cameras {cs}: {int(np.isfinite(e).sum())} points, median error {np.nanmedian(e):.2f} mm")
    o, spread = combine(np.array(per_head))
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
    c = derive_offsets(detector=a.detector)
    save(c, a.out or DATA_DIR / f"{a.detector}.json")
    print(f"median |offset| {np.median(np.linalg.norm(c.offsets, axis=1)):.2f} mm, median spread {np.median(c.spread):.2f} mm")

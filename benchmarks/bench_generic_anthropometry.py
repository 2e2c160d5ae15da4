"""Anthropometric check of the shipped generic head against the ICT-FaceKit heads.

The generic head is fitted to each ICT-FaceKit head (generic neutral + 4 identities) by
similarity + RBF from the 68 landmarks alone; the figure is the distance of the fitted
inner-face vertices (outer skin within 25 mm of a landmark) to the true surface. The eye
proportions (:func:`~workbench.generic.anthropometry.eye_proportions`) of the generic card are
compared with the ICT-FaceKit identities' (they decide whether a detector trained on real
faces can find the card's eye landmarks).
Run alone: ``python -m benchmarks.bench_generic_anthropometry``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from workbench.generic.anthropometry import eye_proportions, eyeball_centres, inner_face_distances
from workbench.generic.model import default_card_path, load_model
from workbench.io.mesh import read_obj
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68
from workbench.landmarks.scheme import IBUG68

ROOT = Path(__file__).resolve().parents[1]
ICT = Path(os.environ.get("WORKBENCH_ASSETS", ROOT.parent / "shared" / "assets")) / "ict_facekit"
ICT_68 = list(ICT_FACEKIT_IBUG68)
SKIN = 14062
"""ICT-FaceKit's skin vertices come first (then eyes, teeth, inner mouth)."""
EYEBALLS = slice(21451, 24591)
"""ICT-FaceKit's eyeball vertices (both eyes), split by the sign of x."""
EYE_UNITS = {"intercanthal_mm": "mm", "biocular_mm": "mm", "fissure_mm": "mm", "canthal_tilt_deg": "deg",
             "fissure_offset_mm": "mm"}


def eye_rows(model, ict_heads: list[tuple[np.ndarray, np.ndarray]]) -> list[dict]:
    """The card's eye proportions, the ICT-FaceKit identities' mean as the peer."""
    ours = eye_proportions(model.landmark_positions(list(IBUG68))[1], eyeball_centres(model.V, model.regions["eyeballs"]))
    peers = [eye_proportions(L, c) for L, c in ict_heads]
    return [{"figure": f"generic card eyes: {k}", "unit": EYE_UNITS[k], "ours": v,
             "peer": float(np.mean([p[k] for p in peers])) if peers else None,
             "peer_name": "ICT-FaceKit identities, mean" if peers else None, "target": None} for k, v in ours.items()]


def ict_head(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An ICT-FaceKit head: V (#V, 3) in mm (all its vertices) and its skin triangles (#F, 3)."""
    V, F, _, _ = read_obj(path)
    return V * 10.0, F[np.all(F < SKIN, axis=1)]


def run() -> list[dict]:
    if not (ICT / "generic_neutral_mesh.obj").is_file():
        return []
    model = load_model(default_card_path())
    rows = []
    paths = [ICT / "generic_neutral_mesh.obj"] + sorted((ICT / "identities").glob("ict_identity_seed*.obj"))
    ict_eyes = []
    for p in paths:
        V, F = ict_head(p)
        if p.parent.name == "identities":
            ict_eyes.append((V[ICT_68], eyeball_centres(V, np.arange(len(V))[EYEBALLS])))
        d = inner_face_distances(model, V, F, V[ICT_68])
        rows.append({"figure": f"inner-face distance median, {p.stem}", "unit": "mm", "ours": float(np.median(d)),
                     "peer": None, "peer_name": None, "target": "<= 1.5"})
        rows.append({"figure": f"inner-face distance p95, {p.stem}", "unit": "mm", "ours": float(np.percentile(d, 95)),
                     "peer": None, "peer_name": None, "target": "<= 5"})
    return rows + eye_rows(model, ict_eyes)


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "generic_anthropometry", **r} for r in run()]))

"""Anthropometric check of the shipped generic head against the ICT-FaceKit heads.

The generic head is fitted to each ICT-FaceKit head (generic neutral + 4 identities) by
similarity + RBF from the 68 landmarks alone; the figure is the distance of the fitted
inner-face vertices (outer skin within 25 mm of a landmark) to the true surface.
Run alone: ``python benchmarks/bench_generic_anthropometry.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.generic.anthropometry import inner_face_distances
from workbench.generic.model import default_card_path, load_model
from workbench.io.mesh import read_obj
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

ICT = Path(__file__).resolve().parents[1].parent.parent / "shared" / "assets" / "ict_facekit"
if not ICT.is_dir():
    ICT = Path("/work/shared/assets/ict_facekit")
ICT_68 = list(ICT_FACEKIT_IBUG68)
SKIN = 14062


def run() -> list[dict]:
    if not (ICT / "generic_neutral_mesh.obj").is_file():
        return []
    model = load_model(default_card_path())
    rows = []
    paths = [ICT / "generic_neutral_mesh.obj"] + sorted((ICT / "identities").glob("ict_identity_seed*.obj"))
    for p in paths:
        V, F, _, _ = read_obj(p)
        V = V * 10.0
        d = inner_face_distances(model, V, F[np.all(F < SKIN, axis=1)], V[ICT_68])
        rows.append({"figure": f"inner-face distance median, {p.stem}", "unit": "mm", "ours": float(np.median(d)),
                     "peer": None, "peer_name": None, "target": "<= 1.5"})
        rows.append({"figure": f"inner-face distance p95, {p.stem}", "unit": "mm", "ours": float(np.percentile(d, 95)),
                     "peer": None, "peer_name": None, "target": "<= 5"})
    return rows


if __name__ == "__main__":
    from run import table

    print(table([{"bench": "generic_anthropometry", **r} for r in run()]))

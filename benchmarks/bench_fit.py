"""Benchmark: RBF with affine term, 100 landmarks -> 100k vertices (fit + evaluate).

Ours (:func:`workbench.core.rbf.rbf_fit`) against ``scipy.interpolate.RBFInterpolator`` with the
same kernel, degree 1 and smoothing, in the same run and on the same data.  Also reports the
largest difference between the two (they solve the same system).  Times are the best of
``REPEATS`` runs (wall clock, s -> ms).

Accuracy with perfect landmarks (third-party data, when ../shared/assets is present): the
ICT-FaceKit neutral head fitted to each of the 4 ICT identities through the 68 landmark vertices
given in ICT's README, inner-face point-to-surface error (median / p95, mm), similarity alone
and RBF: the floor of what the fit can do on that family before landmark noise.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.interpolate import RBFInterpolator

from benchmarks.timing import best_of
from workbench.core.rbf import SCIPY_NAMES, rbf_fit
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

N_CENTRES = 100
N_POINTS = 100_000
REPEATS = 7


def _data(seed: int = 0):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(N_CENTRES, 3)) * 60.0
    Q = P + rng.normal(size=P.shape) * 3.0
    X = rng.normal(size=(N_POINTS, 3)) * 70.0
    return P, Q, X


def run(kernels=("linear", "thin_plate")) -> list[dict]:
    """Rows ``{figure, unit, ours, peer, peer_name, target}`` (see CONTRACT.md)."""
    P, Q, X = _data()
    rows = []
    for kernel in kernels:
        ours_s, a = best_of(lambda: rbf_fit(P, Q, kernel)(X), REPEATS)
        eps = rbf_fit(P, Q, kernel).epsilon
        peer_s, b = best_of(lambda: RBFInterpolator(P, Q, kernel=SCIPY_NAMES[kernel], epsilon=eps, degree=1)(X), REPEATS)
        rows.append({
            "figure": f"rbf fit+eval 100 -> 100k ({kernel})", "unit": "ms",
            "ours": 1e3 * ours_s, "peer": 1e3 * peer_s, "peer_name": "scipy RBFInterpolator",
            "target": "<= 50 ms and < peer" if kernel == "linear" else "< peer",
        })
        rows.append({
            "figure": f"max |ours - scipy| / max |scipy| ({kernel})", "unit": "1",
            "ours": float(np.abs(a - b).max() / np.abs(b).max()), "peer": None, "peer_name": None,
            "target": "<= 1e-8",
        })
    t_fit, _ = best_of(lambda: rbf_fit(P, Q), REPEATS)
    rows.append({"figure": "rbf fit only, 100 centres (linear)", "unit": "ms", "ours": 1e3 * t_fit,
                 "peer": None, "peer_name": None, "target": None})
    return rows + ict_rows()


ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", Path(__file__).resolve().parents[2] / "shared" / "assets"))
ICT = ASSETS / "ict_facekit"
ICT_LANDMARKS = list(ICT_FACEKIT_IBUG68)  # ICT-FaceKit README: Multi-PIE 68-point vertex indices
ICT_SKIN = 14062  # vertices 0..14061: the skin shell


def ict_rows() -> list[dict]:
    """Inner-face error of the ICT neutral fitted to ICT identities 1-4 (68 exact landmarks)."""
    if not (ICT / "generic_neutral_mesh.obj").is_file():
        return []
    from workbench.core.rayscene import RayScene
    from workbench.fit.model_fit import fit_landmarks
    from workbench.fit.surface_error import error_report
    from workbench.generic.skin import near_landmarks
    from workbench.io.mesh import read_mesh

    V0, F0 = read_mesh(ICT / "generic_neutral_mesh.obj")
    V0, F = 10.0 * V0[:ICT_SKIN], F0[np.all(F0 < ICT_SKIN, axis=1)]  # cm -> mm, skin only
    rows = []
    for seed in (1, 2, 3, 4):
        V1 = 10.0 * read_mesh(ICT / "identities" / f"ict_identity_seed{seed}.obj")[0][:ICT_SKIN]
        fit = fit_landmarks(V0[ICT_LANDMARKS], V1[ICT_LANDMARKS])
        Vs = fit.similarity(V0)
        inner = {"inner": near_landmarks(Vs, Vs[ICT_LANDMARKS], 25.0)}
        scene = RayScene(V1, F)
        rbf = error_report(fit(V0), scene, inner)[1]["inner"]
        sim = error_report(Vs, scene, inner)[1]["inner"]
        for stat in ("median", "p95"):
            rows.append({"figure": f"ICT identity {seed} inner-face error {stat}, 68 exact landmarks", "unit": "mm",
                         "ours": rbf[stat], "peer": sim[stat], "peer_name": "similarity only", "target": None})
    return rows


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "fit", **r} for r in run()]))

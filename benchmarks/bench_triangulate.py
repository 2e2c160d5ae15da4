"""Triangulation speed and accuracy: our vectorized solver vs pycolmap, same observations, same run.

10 000 synthetic points on a head-sized surface seen by 3 OPENCV cameras (f = 1500 px,
k1 = -0.12), 0.5 px Gaussian landmark noise. "Ours" is the whole
:func:`workbench.reconstruct.triangulate.triangulate` (undistortion, batched DLT, LM refinement,
covariance, angles, outlier test); pycolmap's peer is ``estimate_triangulation`` per point
(its LO-RANSAC multi-view triangulation, angular error) and, for the refinement, its bundle
adjustment with all cameras fixed (the same objective as ours).

    python -m benchmarks.bench_triangulate
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from benchmarks.timing import best_of

N_POINTS = 10_000
NOISE_PX = 0.5


def run() -> list[dict]:
    from workbench.reconstruct.colmap import build_reconstruction, colmap_bundle_adjust, colmap_triangulate, points_of
    from workbench.reconstruct.triangulate import refine_points, triangulate
    from workbench.synth.three_views import head_points, observe, three_cameras

    cams = three_cameras()
    X = head_points(N_POINTS, seed=0)
    obs = observe(cams, X, NOISE_PX, seed=1)
    t_ours, tri = best_of(lambda: triangulate(cams, obs))
    used = tri.used
    t_colmap, Xc = best_of(lambda: colmap_triangulate(cams, obs, used), repeat=1)

    def ba():
        rec, ids = build_reconstruction(cams, obs, used, Xc)
        t = time.perf_counter()
        colmap_bundle_adjust(rec)
        return time.perf_counter() - t, points_of(rec, ids)

    t_ba, Xb = ba()
    t_ref, _ = best_of(lambda: refine_points(cams, obs, used, Xc))
    rmse = lambda Y: float(np.sqrt(np.mean(np.sum((Y - X) ** 2, axis=1))))  # noqa: E731
    clean = observe(cams, X[:1000], 0.0)
    exact = float(np.linalg.norm(triangulate(cams, clean).X - X[:1000], axis=1).max())
    exact_c = float(np.linalg.norm(colmap_triangulate(cams, clean, np.ones(clean.shape[:2], bool)) - X[:1000], axis=1).max())
    return [
        {"figure": f"triangulate {N_POINTS} points, 3 views (full)", "unit": "s", "ours": t_ours, "peer": t_colmap,
         "peer_name": "pycolmap estimate_triangulation", "target": "< 1 s"},
        {"figure": f"refine {N_POINTS} points, cameras fixed", "unit": "s", "ours": t_ref, "peer": t_ba,
         "peer_name": "pycolmap bundle_adjustment", "target": None},
        {"figure": "max |ours - pycolmap BA|", "unit": "mm", "ours": float(np.linalg.norm(tri.X - Xb, axis=1).max()),
         "peer": None, "peer_name": None, "target": "< 1e-4 mm"},
        {"figure": f"RMSE vs truth, {NOISE_PX} px noise", "unit": "mm", "ours": rmse(tri.X), "peer": rmse(Xc),
         "peer_name": "pycolmap estimate_triangulation", "target": None},
        {"figure": "predicted 1-sigma (RMS)", "unit": "mm", "ours": float(np.sqrt(np.mean(tri.sigma_mm**2))),
         "peer": rmse(tri.X), "peer_name": "measured RMSE", "target": "within 25 %"},
        {"figure": "max error, noise-free (1000 points)", "unit": "mm", "ours": exact, "peer": exact_c,
         "peer_name": "pycolmap estimate_triangulation", "target": "< 1e-6 mm"},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "triangulate", **r} for r in run()]))

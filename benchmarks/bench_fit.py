"""Benchmark: RBF with affine term, 100 landmarks -> 100k vertices (fit + evaluate).

Ours (:func:`workbench.fit.rbf.rbf_fit`) against ``scipy.interpolate.RBFInterpolator`` with the
same kernel, degree 1 and smoothing, in the same run and on the same data.  Also reports the
largest difference between the two (they solve the same system).  Times are the best of
``REPEATS`` runs (wall clock, s -> ms).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.interpolate import RBFInterpolator

from workbench.fit.rbf import SCIPY_NAMES, rbf_fit

N_CENTRES = 100
N_POINTS = 100_000
REPEATS = 7


def _data(seed: int = 0):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(N_CENTRES, 3)) * 60.0
    Q = P + rng.normal(size=P.shape) * 3.0
    X = rng.normal(size=(N_POINTS, 3)) * 70.0
    return P, Q, X


def _best(fn) -> tuple[float, np.ndarray]:
    best, out = np.inf, None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run(kernels=("linear", "thin_plate")) -> list[dict]:
    """Rows ``{figure, unit, ours, peer, peer_name, target}`` (see CONTRACT.md)."""
    P, Q, X = _data()
    rows = []
    for kernel in kernels:
        ours_s, a = _best(lambda: rbf_fit(P, Q, kernel)(X))
        eps = rbf_fit(P, Q, kernel).epsilon
        peer_s, b = _best(lambda: RBFInterpolator(P, Q, kernel=SCIPY_NAMES[kernel], epsilon=eps, degree=1)(X))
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
    t_fit, _ = _best(lambda: rbf_fit(P, Q))
    rows.append({"figure": "rbf fit only, 100 centres (linear)", "unit": "ms", "ours": 1e3 * t_fit,
                 "peer": None, "peer_name": None, "target": None})
    return rows


if __name__ == "__main__":
    for r in run():
        peer = "" if r["peer"] is None else f"  {r['peer_name']}: {r['peer']:.4g}"
        print(f"{r['figure']:<48} {r['ours']:.4g} {r['unit']}{peer}  target {r['target']}")

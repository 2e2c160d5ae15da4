"""The regularised solve: offsets that follow the measurements where they are confident and are a
smooth skin everywhere else.

Energy (one scalar offset ``d_i`` per skin vertex, along its fitted normal, mm)::

    E(d) = sum_i c_i (d_i - d*_i)^2  +  lambda |L d|^2  +  w_a sum_{i in anchors} d_i^2  +  mu sum_{i unseen} d_i^2

- ``c_i, d*_i``: confidence and measured offset of the data term (0 where nothing was measured);
- ``L``: the mesh Laplacian (libigl's cotangent matrix, or the uniform graph Laplacian). The
  penalty on ``L d`` (a thin-plate / biharmonic energy of the displacement, as in Laplacian
  surface editing) lets smooth fields through and damps what varies from vertex to vertex;
- anchors: vertices that keep the landmark fit (the landmark vertices), a soft ``d = 0``;
- ``mu``: a small pull to 0 on the *unseen* vertices (fewer than two cameras see them), so that
  a region nobody sees inherits the displacement of its surroundings smoothly and lets it decay
  to 0 (the landmark fit) over a distance of about ``(lambda / mu)^(1/4)`` edges (the decay
  length of the fourth-order equation ``lambda d'''' + mu d = 0``), instead of extrapolating it.
  Seen vertices get no such pull, so it biases nothing the views constrain; a seen vertex
  without a match this round (no texture, peak outside the search range) is filled from its
  neighbours by the smoothness term alone.

The minimiser solves the sparse symmetric positive definite system
``(C + lambda L^T L + W_a + M) d = C d*`` with ``M = diag(mu [i unseen])``, by libigl's
``min_quad_with_fixed`` (a sparse Cholesky, LDL^T, of Eigen: about twice as fast as SciPy's
general sparse LU on this matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np
import scipy.sparse as sp

FLOOR = 1e-6
"""Fraction of ``mu`` every vertex gets: keeps the system definite where the smoothness term has
a null space without data (a vertex in no skin triangle, a seen island without one match)."""

LAPLACIANS = ("cotangent", "uniform")
"""The Laplacians :func:`laplacian` builds."""


@dataclass(frozen=True)
class PriorOptions:
    """Weights of the regularised solve (module docstring).

    Attributes
    ----------
    smoothness : lambda, relative to a data weight of 1 (full confidence).
    anchor_weight : w_a of an anchor vertex.
    decay : mu, the pull of an unseen vertex towards 0.
    laplacian : ``"cotangent"`` (libigl ``cotmatrix``) or ``"uniform"`` (graph Laplacian).
    """

    smoothness: float = 2.0
    anchor_weight: float = 10.0
    decay: float = 3e-3
    laplacian: str = "cotangent"


@dataclass(frozen=True)
class Solved:
    """Offsets and the energy terms at the minimum.

    Attributes
    ----------
    offset : (n,) mm. energies : ``{"data", "smooth", "anchor", "decay", "total"}`` in mm^2.
    """

    offset: np.ndarray
    energies: dict[str, float]


def laplacian(V: np.ndarray, F: np.ndarray, kind: str = "cotangent") -> sp.csr_matrix:
    """(#V, #V) Laplacian of the mesh: libigl's cotangent matrix (negative semi-definite, rows sum
    to 0) or the uniform graph Laplacian ``A - diag(degree)``; vertices in no triangle get a zero row."""
    if kind not in LAPLACIANS:
        raise ValueError(f"laplacian must be one of {LAPLACIANS}, got {kind!r}")
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if kind == "cotangent":
        return sp.csr_matrix(igl.cotmatrix(V, F))
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    A = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(len(V), len(V)))
    A = ((A + A.T) > 0).astype(np.float64)
    return sp.csr_matrix(A - sp.diags(np.asarray(A.sum(axis=1)).ravel()))


def solve_offsets(L: sp.spmatrix, target: np.ndarray, confidence: np.ndarray, anchors: np.ndarray,
                  options: PriorOptions = PriorOptions(), unseen: np.ndarray | None = None) -> Solved:
    """Minimise the energy of the module docstring.

    Parameters
    ----------
    L : (n, n) sparse Laplacian of the skin (:func:`laplacian`).
    target : (n,) measured offsets d*, mm (any value where ``confidence`` is 0).
    confidence : (n,) data weights c_i >= 0.
    anchors : (k,) int vertex indices held softly at 0.
    options : lambda, anchor weight, mu.
    unseen : (n,) bool, the vertices pulled towards 0 by mu (default: those with confidence 0).
    """
    n = L.shape[0]
    c = np.asarray(confidence, dtype=np.float64)
    b = c * np.where(c > 0, target, 0.0)
    wa = np.zeros(n)
    wa[np.asarray(anchors, dtype=np.int64)] = options.anchor_weight
    LtL = (L.T @ L).tocsc()
    mu = options.decay * (c <= 0 if unseen is None else np.asarray(unseen, dtype=bool)) + options.decay * FLOOR
    A = sp.diags(c + wa + mu) + options.smoothness * LtL
    none = np.zeros(0, dtype=np.int64)
    d = igl.min_quad_with_fixed(sp.csc_matrix(A), -b[:, None], none, np.zeros((0, 1)),
                                sp.csc_matrix((0, n)), np.zeros((0, 1)), True)[:, 0]
    r = d - np.where(c > 0, target, 0.0)
    Ld = L @ d
    e = {"data": float(np.sum(c * r * r)), "smooth": float(options.smoothness * Ld @ Ld),
         "anchor": float(np.sum(wa * d * d)), "decay": float(np.sum(mu * d * d))}
    e["total"] = sum(e.values())
    return Solved(d, e)

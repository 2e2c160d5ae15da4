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
from typing import Literal

import igl
import numpy as np
from pydantic import BaseModel, ConfigDict, Field
import scipy.sparse as sp

FLOOR = 1e-6
"""Fraction of ``mu`` every vertex gets: keeps the system definite where the smoothness term has
a null space without data (a vertex in no skin triangle, a seen island without one match)."""

LAPLACIANS = ("cotangent", "uniform")
"""The Laplacians :func:`laplacian` builds."""


class PriorOptions(BaseModel):
    """Weights of the regularised solve (module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    smoothness: float = Field(2.0, gt=0, description="lambda of the bilaplacian prior, relative to a data weight of 1 (full confidence)")
    anchor_weight: float = Field(10.0, ge=0, description="w_a: weight of an anchor (landmark) vertex keeping the fit")
    decay: float = Field(3e-3, ge=0, description="mu: pull of a vertex fewer than two cameras see towards the fit")
    laplacian: Literal["cotangent", "uniform"] = Field("cotangent", description="cotangent (libigl cotmatrix) or uniform (graph Laplacian)")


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
                  options: PriorOptions = PriorOptions(), unseen: np.ndarray | None = None,
                  robust_mm: float | None = None) -> Solved:
    """Minimise the energy of the module docstring.

    Parameters
    ----------
    L : (n, n) sparse Laplacian of the skin (:func:`laplacian`).
    target : (n,) measured offsets d*, mm (any value where ``confidence`` is 0).
    confidence : (n,) data weights c_i >= 0.
    anchors : (k,) int vertex indices held softly at 0.
    options : lambda, anchor weight, mu.
    unseen : (n,) bool, the vertices pulled towards 0 by mu (default: those with confidence 0).
    robust_mm : None for the plain least-squares solve; else the scale s of one reweighting step
        (iteratively reweighted least squares with Cauchy weights): after a first solve each data
        weight becomes ``c_i / (1 + (r_i / s)^2)`` with ``r_i = d_i - d*_i`` and the system is
        solved again, so a measurement the smooth surface cannot follow (a false match) loses its
        pull instead of denting the skin around it.

    Returns
    -------
    Solved, its energies with the final weights, plus ``"downweighted"``: the number of data
    weights the reweighting more than halved (0 without it).
    """
    n = L.shape[0]
    c = np.asarray(confidence, dtype=np.float64)
    t = np.where(c > 0, target, 0.0)
    wa = np.zeros(n)
    wa[np.asarray(anchors, dtype=np.int64)] = options.anchor_weight
    mu = options.decay * (c <= 0 if unseen is None else np.asarray(unseen, dtype=bool)) + options.decay * FLOOR
    base = (options.smoothness * (L.T @ L) + sp.diags(wa + mu)).tocsc()
    d = _minimise(base, c, t)
    w, down = c, 0
    if robust_mm is not None:
        w = c / (1.0 + ((d - t) / robust_mm) ** 2)
        down = int(np.sum(w < 0.5 * c))
        d = _minimise(base, w, t)
    r, Ld = d - t, L @ d
    e = {"data": float(np.sum(w * r * r)), "smooth": float(options.smoothness * Ld @ Ld),
         "anchor": float(np.sum(wa * d * d)), "decay": float(np.sum(mu * d * d))}
    e["total"] = sum(e.values())
    e["downweighted"] = down
    return Solved(d, e)


def _minimise(base: sp.csc_matrix, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """argmin of ``d^T (base + diag(w)) d / 2 - (w t)^T d``: the SPD system by libigl's sparse LDL^T."""
    A = sp.csc_matrix(base + sp.diags(w))
    none = np.zeros(0, dtype=np.int64)
    return igl.min_quad_with_fixed(A, -(w * t)[:, None], none, np.zeros((0, 1)),
                                   sp.csc_matrix((0, len(w))), np.zeros((0, 1)), True)[:, 0]

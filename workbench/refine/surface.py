"""Dense refinement of a fitted mesh: its skin moved along the normals until the views agree.

:func:`refine_surface` runs the coarse-to-fine rounds of docs/method.md#dense-refinement:

1. visibility of every skin vertex on the current surface (:func:`~workbench.refine.visibility.seeing`);
2. the photometric data term, the offset along the fitted normal at which the patch NCC between
   the views peaks (:func:`~workbench.refine.photometric.measure_offsets`), plus any extra offset
   targets the caller supplies (e.g. the silhouette targets of the fit stage);
3. the regularised solve for all skin offsets (:func:`~workbench.refine.prior.solve_offsets`):
   confident measurements are followed, the rest is filled smoothly, the anchors (landmark
   vertices) keep the fit;

and after the last round moves the other card parts by the smooth extension of the skin's
displacement and removes any flip (:mod:`workbench.refine.extend`).

The unknown is one scalar offset per skin vertex along its fitted vertex normal (a height field
over the fitted surface): a third of the unknowns of a free 3D displacement, no tangential
sliding for the data term to be blind to (NCC along a patch constrains the depth, not the
position within the surface), and no folds for offsets small against the curvature radius.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.core.errors import FieldError
from workbench.core.mesh import flipped, face_cross, vertex_normals
from workbench.core.rayscene import RayScene
from workbench.progress import no_progress
from workbench.refine.extend import extend_displacement, unflip
from workbench.refine.photometric import Measurement, PatchOptions, Probe, Search, measure_offsets
from workbench.refine.prior import PriorOptions, laplacian, solve_offsets
from workbench.refine.views import Views
from workbench.refine.visibility import seeing

DEFAULT_SCHEDULE = tuple(Search(level=a, half_range_mm=b, steps=c) for a, b, c in ((2, 3.0, 13), (1, 1.0, 11), (0, 0.6, 13), (0, 0.3, 13)))
"""Coarse to fine: +-3 mm in 0.5 mm steps at 1/4 resolution, +-1 mm in 0.2 mm at 1/2, then
+-0.6 mm in 0.1 mm and +-0.3 mm in 0.05 mm at full resolution, each round re-measured on the
surface the previous one left. Each range is about three times the step before it, so a point
the smoothing left a few steps off is still bracketed."""


class RefineOptions(BaseModel):
    """Parameters of :func:`refine_surface` (the refine stage's ``options`` section).

    ``robust_steps`` is on by default: on the shipped sample rig (smooth synthetic skin, where NCC
    finds false matches) 3 steps took the inner face from 0.12 / 1.12 mm (median / p95, plain)
    to 0.10 / 0.75 mm; on a noise-textured render of the fitted card, where nothing is a false
    match, it costs p95 (0.24 -> 0.32 mm) by discounting true measurements the smoothness prior
    lags behind.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    schedule: tuple[Search, ...] = Field(DEFAULT_SCHEDULE, min_length=1, description="the rounds, coarse to fine (one search and one solve each)")
    patch: PatchOptions = Field(default_factory=PatchOptions, description="matching patch and its acceptance")
    prior: PriorOptions = Field(default_factory=PriorOptions, description="weights of the regularised solve")
    min_cos: float = Field(0.2, ge=0, lt=1, description="smallest cosine between a vertex normal and the direction to a camera that sees it")
    rbf_spacing_mm: float = Field(15.0, gt=0, description="voxel size of the skin centres of the extension to the other card parts, mm")
    robust_steps: float | None = Field(3.0, gt=0, description="robust reweighting scale in candidate steps of the round (null: plain least squares)")
    eyelid_margin_mm: float = Field(10.0, ge=0, description="skin within this of the eyeballs (the lids) moves with them, not on its own (refine.card.near_eyeballs), mm")


@dataclass(frozen=True)
class OffsetTargets:
    """Offset measurements from another source (e.g. silhouettes), joined to the data term.

    Attributes
    ----------
    vertices : (k,) int vertex indices (of the whole mesh; non-skin ones are ignored).
    offsets : (k,) target offsets along the fitted normal (:func:`search_directions`), mm, absolute.
    weights : (k,) data weights (1 = a full-confidence photometric match).
    """

    vertices: np.ndarray
    offsets: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class Refined:
    """The refined mesh and what the refinement knows about it.

    Attributes
    ----------
    V : (#V, 3) refined vertices, mm (no triangle flipped relative to the input).
    displacement : (#V, 3) ``V - V_input``, mm.
    offset : (#V,) skin offsets along the fitted normals, mm (0 off the skin).
    confidence : (#V,) data confidence of the last round in [0, 1] (0 off the skin and where unmeasured).
    ncc : (#V,) mean NCC at the last round's peak (NaN where not measured).
    views : (#V,) int number of cameras that saw the vertex in the last round (0 off the skin).
    info : ``{"rounds": [...], "vertices": ..., "skin": ..., "flips_fixed": ..., "flipped": 0, "seconds": ...}``.
    """

    V: np.ndarray
    displacement: np.ndarray
    offset: np.ndarray
    confidence: np.ndarray
    ncc: np.ndarray
    views: np.ndarray
    info: dict


def search_directions(V: np.ndarray, F: np.ndarray, skin: np.ndarray) -> np.ndarray:
    """(#V, 3) unit search direction of every vertex: its area-weighted normal over the skin's
    triangles (those with three skin vertices), over all triangles where it is in no skin triangle.

    The skin's own triangles keep a lip or lid vertex from tilting towards the mouth cavity or
    eye socket it borders.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    Fs = F[np.all(skin[F], axis=1)]
    N = vertex_normals(V, F)
    inside = np.zeros(len(V), dtype=bool)
    inside[Fs.ravel()] = True
    N[inside] = vertex_normals(V, Fs)[inside]
    return N


def targets_along_normals(V: np.ndarray, N: np.ndarray, vertices: np.ndarray, points: np.ndarray,
                          weights: np.ndarray | float = 1.0) -> OffsetTargets:
    """3D targets of some vertices (e.g. :class:`workbench.fit.silhouette_fit.SilhouetteTargets`)
    as :class:`OffsetTargets`: the component of ``points - V[vertices]`` along ``N[vertices]``.

    Parameters
    ----------
    V : (#V, 3) the input (fitted) vertices, mm; N : (#V, 3) the search directions
        (:func:`search_directions`); vertices : (k,) int; points : (k, 3) targets, mm;
        weights : (k,) or a scalar data weight.
    """
    vertices = np.asarray(vertices, dtype=np.int64)
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    off = np.einsum("ij,ij->i", P - V[vertices], N[vertices])
    return OffsetTargets(vertices, off, np.broadcast_to(np.asarray(weights, dtype=np.float64), off.shape).copy())


def refine_surface(V: np.ndarray, F: np.ndarray, skin: np.ndarray, views: Views, anchors: np.ndarray | None = None,
                   options: RefineOptions = RefineOptions(),
                   extra: Callable[[np.ndarray], OffsetTargets] | None = None, progress=no_progress) -> Refined:
    """Refine the skin of (V, F) photometrically and carry the other parts along (module docstring).

    Parameters
    ----------
    V : (#V, 3) fitted vertices, mm; F : (#F, 3) triangles (outward winding).
    skin : (#V,) bool, the vertices to match (True) and the parts carried along (False).
    views : the calibrated views (:func:`~workbench.refine.views.make_views`).
    anchors : (k,) int vertex indices that keep the fit (soft d = 0), e.g. the landmark vertices.
    options : schedule, patch, prior, visibility and extension parameters.
    extra : optional ``current V (#V, 3) -> OffsetTargets`` called every round (e.g. silhouettes).
    progress : ``progress(iterable, total, description)`` shown over the rounds (:mod:`workbench.progress`).

    Raises
    ------
    FieldError
        ``skin`` of the wrong shape or empty; ``images`` when no skin vertex finds a match in the
        first round (no texture where the mesh projects, or the mesh is not where the cameras look).
    """
    t_start = time.perf_counter()
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    skin = np.asarray(skin, dtype=bool)
    if skin.shape != (len(V),) or not skin.any():
        raise FieldError("skin", f"expected a non-empty (#V,) = ({len(V)},) bool mask, got shape {skin.shape} with {int(skin.sum())} True")
    sidx = np.flatnonzero(skin)
    local = np.full(len(V), -1, dtype=np.int64)
    local[sidx] = np.arange(len(sidx))
    Fs = F[np.all(skin[F], axis=1)]
    N0 = search_directions(V, F, skin)[sidx]
    L = laplacian(V[sidx], local[Fs], options.prior.laplacian)
    anchor_local = local[np.asarray([] if anchors is None else anchors, dtype=np.int64)]
    anchor_local = anchor_local[anchor_local >= 0]
    d = np.zeros(len(sidx))
    rounds, m = [], None
    schedule = list(enumerate(options.schedule))
    for k, search in progress(schedule, total=len(schedule), description="refine: rounds"):
        d, m, row = _round(V, (F, Fs), (sidx, N0, L, anchor_local), d, views, search, options, extra)
        if k == 0 and not np.any(m.confidence > 0):
            raise FieldError("images", f"no skin vertex found a photometric match ({int(np.sum(m.views >= 2))} of {len(sidx)} seen by 2 or more cameras): "
                             "the images show no texture where the mesh projects, or the mesh is not where the cameras look")
        rounds.append(row)
    return _finish(V, F, (skin, sidx, N0), d, m, options, {"rounds": rounds, "t_start": t_start})


def _round(V, faces, skin_data, d, views: Views, search: Search, options: RefineOptions, extra):
    """One round: visibility, data term (+ extra targets), solve. Returns (d, Measurement, info row)."""
    F, Fs = faces
    sidx, N0, L, anchors = skin_data
    t0 = time.perf_counter()
    X = V.copy()
    X[sidx] += d[:, None] * N0
    Nt = vertex_normals(X, Fs)[sidx]
    margin = (options.patch.size // 2 + 1) * options.patch.spacing_px * 2.0**search.level + 2.0
    seen = seeing(RayScene(X, F), views, X[sidx], Nt, options.min_cos, margin)
    t1 = time.perf_counter()
    m = measure_offsets(Probe(V[sidx], N0, d, Nt), views, seen, search, options.patch)
    t2 = time.perf_counter()
    target, weight = _with_extra(m, extra(X) if extra is not None else None, sidx, len(V))
    robust = None if options.robust_steps is None else options.robust_steps * (search.deltas[1] - search.deltas[0])
    solved = solve_offsets(L, target, weight, anchors, options.prior, (m.views < 2) & (weight <= 0), robust)
    t3 = time.perf_counter()
    ok = m.confidence > 0
    row = {"level": search.level, "half_range_mm": search.half_range_mm, "steps": search.steps,
           "seen_2plus": int(np.sum(m.views >= 2)), "matched": int(ok.sum()),
           "median_ncc": float(np.median(m.ncc[ok])) if ok.any() else float("nan"),
           "extra_targets": int(np.sum(weight > m.confidence)),
           "median_step_mm": float(np.median(np.abs(solved.offset - d))), "energies": solved.energies,
           "seconds": {"visibility": t1 - t0, "data": t2 - t1, "solve": t3 - t2}}
    return solved.offset, m, row


def _with_extra(m: Measurement, extra: OffsetTargets | None, sidx: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The data term's (target, weight) per skin vertex with the extra targets averaged in by weight."""
    target, weight = m.target.copy(), m.confidence.copy()
    if extra is None or len(extra.vertices) == 0:
        return target, weight
    local = np.full(n, -1, dtype=np.int64)
    local[sidx] = np.arange(len(sidx))
    j = local[np.asarray(extra.vertices, dtype=np.int64)]
    keep = j >= 0
    j, o, w = j[keep], np.asarray(extra.offsets, float)[keep], np.asarray(extra.weights, float)[keep]
    tw = np.zeros(len(sidx))
    np.add.at(tw, j, w)
    to = np.zeros(len(sidx))
    np.add.at(to, j, w * o)
    total = weight + tw
    with np.errstate(invalid="ignore", divide="ignore"):
        target = np.where(tw > 0, (weight * target + to) / total, target)
    return target, total


def _finish(V, F, skin_data, d, m: Measurement, options: RefineOptions, info: dict) -> Refined:
    """Extend the skin displacement to the other parts, remove flips, assemble the result."""
    skin, sidx, N0 = skin_data
    D = np.zeros_like(V)
    D[sidx] = d[:, None] * N0
    D = extend_displacement(V, F, D, skin, options.rbf_spacing_mm)
    V1, fixed = unflip(V, V + D, F)
    n = len(V)
    offset, conf, ncc, views = np.zeros(n), np.zeros(n), np.full(n, np.nan), np.zeros(n, dtype=np.int64)
    offset[sidx] = np.einsum("ij,ij->i", V1[sidx] - V[sidx], N0)
    conf[sidx], ncc[sidx], views[sidx] = m.confidence, m.ncc, m.views
    t_start = info.pop("t_start")
    info.update({"vertices": n, "skin": int(len(sidx)), "flips_fixed": fixed,
                 "flipped": int(flipped(face_cross(V, F), V1, F).sum()), "seconds": time.perf_counter() - t_start})
    return Refined(V1, V1 - V, offset, conf, ncc, views, info)

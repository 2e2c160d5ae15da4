"""The photometric data term: the offset along the normal at which the views agree, by patch NCC.

For every surface point seen by at least two cameras (:func:`~workbench.refine.visibility.seeing`)
a square patch of ``size x size`` samples is laid in the point's tangent plane, its samples about
``spacing_px`` pixels apart in the point's *reference* view (the seeing camera that looks at it
most frontally). The patch is moved along the search direction (the fitted vertex normal) to
each candidate offset; at each, every seeing camera's image is sampled bilinearly at the
patch's projection through the real camera (distortion included), and the zero-mean
normalised cross-correlation (NCC) between the reference view and each other view is averaged
over the other views. The candidate with the best score, refined by a parabola through it and
its two neighbours, is the measured offset; the score at the peak is the match's quality.

Choices
-------
* NCC of zero-mean patches is invariant to a gain and an offset of the intensities per view and
  patch, i.e. to the shading and exposure differences between cameras (Furukawa & Ponce's PMVS
  photo-consistency).
* The patch is planar and its projection into a view is taken as affine about the patch centre
  (the centre projected exactly for every candidate, the two tangent steps by central
  differences at the current offset). Over a patch of a few pixels the neglected perspective
  and distortion curvature move a sample by far less than 0.01 px.
* Confidence ``c = clip((ncc - min_ncc) / (1 - min_ncc), 0, 1)``, and 0 when the reference
  patch has no texture (grey std below ``min_std``: NCC of noise) or fewer than two cameras see
  the point. A peak at either end of the candidate range is not bracketed (the true offset may
  lie beyond it): it counts as a clamped step to that end, no parabola, with its confidence
  times ``edge_weight``, so that a point the previous round left further off than this round's
  range still moves the right way instead of being dropped.
* Work is vectorised over points, candidates and samples (one bilinear gather per view and
  chunk of points); there is no Python loop over points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.refine.views import Views

CHUNK = 4096
"""Points per vectorised block (bounds the memory of the (points, candidates, samples) arrays)."""


class Search(BaseModel):
    """One round of the coarse-to-fine search."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    level: int = Field(ge=0, description="pyramid level the patches are sampled at (0 = full resolution)")
    half_range_mm: float = Field(gt=0, description="candidates span the current offset +- this, mm")
    steps: int = Field(ge=3, description="number of candidates (odd), evenly spaced")

    @property
    def deltas(self) -> np.ndarray:
        """(steps,) candidate offsets relative to the current one, mm."""
        return np.linspace(-self.half_range_mm, self.half_range_mm, int(self.steps))


class PatchOptions(BaseModel):
    """The matching patch and its acceptance."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    size: int = Field(7, ge=3, description="samples per side (odd)")
    spacing_px: float = Field(1.0, gt=0, description="sample spacing in the reference view at the search level, px")
    min_ncc: float = Field(0.5, ge=-1, lt=1, description="mean NCC at which the confidence starts to rise above 0")
    min_std: float = Field(2e-3, ge=0, description="smallest grey standard deviation (0..1 scale) of a reference patch worth matching")
    edge_weight: float = Field(0.5, ge=0, le=1, description="confidence factor of a peak at either end of the candidate range")


@dataclass(frozen=True)
class Probe:
    """Surface points and how they may move.

    Attributes
    ----------
    base : (M, 3) points before any offset (the fitted vertices), mm.
    direction : (M, 3) unit search directions (the fitted vertex normals).
    offset : (M,) current offsets along ``direction``, mm (the points are ``base + offset * direction``).
    normal : (M, 3) unit normals of the current surface (orient the tangent patches).
    """

    base: np.ndarray
    direction: np.ndarray
    offset: np.ndarray
    normal: np.ndarray

    @property
    def points(self) -> np.ndarray:
        """(M, 3) current points, mm."""
        return self.base + self.offset[:, None] * self.direction


@dataclass(frozen=True)
class Measurement:
    """What the data term found per point.

    Attributes
    ----------
    target : (M,) measured offset along the search direction (absolute, like ``Probe.offset``), mm;
        the current offset where nothing was measured.
    ncc : (M,) mean NCC at the peak (NaN where not measured).
    confidence : (M,) in [0, 1] (see the module notes).
    views : (M,) int number of cameras that see the point.
    """

    target: np.ndarray
    ncc: np.ndarray
    confidence: np.ndarray
    views: np.ndarray


def tangent_frames(N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two (M, 3) unit tangents ``t1, t2`` with ``(t1, t2, N)`` right-handed and orthonormal."""
    N = np.asarray(N, dtype=np.float64)
    axis = np.zeros_like(N)
    axis[np.arange(len(N)), np.argmin(np.abs(N), axis=1)] = 1.0
    t1 = np.cross(N, axis)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(N, t1)


def reference_views(views: Views, X: np.ndarray, N: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """(M,) index of the seeing camera that looks most frontally at each point (-1 if none sees it)."""
    cos = np.full(seen.shape, -np.inf)
    for c, cam in enumerate(views.cameras):
        d = cam.center - X
        cos[c] = np.einsum("ij,ij->i", N, d) / np.linalg.norm(d, axis=1)
    cos[~seen] = -np.inf
    return np.where(seen.any(axis=0), np.argmax(cos, axis=0), -1)


def measure_offsets(probe: Probe, views: Views, seen: np.ndarray, search: Search,
                    patch: PatchOptions = PatchOptions()) -> Measurement:
    """Measure the photo-consistent offset of every point (module docstring).

    Parameters
    ----------
    probe : the points, their search directions, current offsets and normals.
    views : the cameras and grey pyramids (``search.level`` must exist).
    seen : (#cameras, M) bool visibility of the current points.
    search : the candidate offsets and pyramid level of this round.
    patch : patch size, spacing and acceptance thresholds.
    """
    M = len(probe.base)
    count = seen.sum(axis=0).astype(np.int64)
    target, ncc, conf = probe.offset.astype(np.float64).copy(), np.full(M, np.nan), np.zeros(M)
    idx = np.flatnonzero(count >= 2)
    if search.level >= views.levels:
        raise ValueError(f"search level {search.level} but the views have {views.levels} pyramid levels")
    if len(idx):
        X = probe.points
        ref = reference_views(views, X[idx], probe.normal[idx], seen[:, idx])
        for a in range(0, len(idx), CHUNK):
            sl = slice(a, a + CHUNK)
            scores, textured = _chunk_scores(probe, views, seen[:, idx[sl]], ref[sl], idx[sl], search, patch)
            t, s, c = _peaks(scores, search, patch)
            target[idx[sl]] = probe.offset[idx[sl]] + t
            ncc[idx[sl]] = s
            conf[idx[sl]] = np.where(textured, c, 0.0)
    return Measurement(target, ncc, conf, count)


def _chunk_scores(probe: Probe, views: Views, seen: np.ndarray, ref: np.ndarray, idx: np.ndarray,
                  search: Search, patch: PatchOptions) -> tuple[np.ndarray, np.ndarray]:
    """(n, steps) mean NCC of each point and candidate against its reference view, and (n,) bool
    reference patch textured enough."""
    X = probe.base[idx] + probe.offset[idx, None] * probe.direction[idx]
    P = X[:, None, :] + search.deltas[None, :, None] * probe.direction[idx, None, :]
    t1, t2 = tangent_frames(probe.normal[idx])
    scale = 2.0 ** search.level
    h = np.empty(len(idx))
    for c in np.unique(ref):
        cam, sel = views.cameras[c], ref == c
        h[sel] = patch.spacing_px * scale * cam.to_camera(X[sel])[:, 2] / cam.K[0, 0]
    A, B = h[:, None] * t1, h[:, None] * t2
    k2 = patch.size * patch.size
    Zr = np.zeros((len(idx), len(search.deltas), k2), dtype=np.float32)
    std = np.zeros(len(idx))
    for c in np.unique(ref):
        sel = ref == c
        Zr[sel], s = _patches(views, c, search.level, (P[sel], A[sel], B[sel]), patch.size)
        std[sel] = s[:, len(search.deltas) // 2]
    total = np.zeros((len(idx), len(search.deltas)))
    pairs = np.zeros(len(idx))
    for c in range(len(views.cameras)):
        sel = np.flatnonzero(seen[c] & (ref != c))
        if len(sel):
            Zc, _ = _patches(views, c, search.level, (P[sel], A[sel], B[sel]), patch.size)
            total[sel] += np.einsum("ndk,ndk->nd", Zr[sel], Zc)
            pairs[sel] += 1
    return total / np.maximum(pairs, 1)[:, None], std >= patch.min_std


def _patches(views: Views, c: int, level: int, geometry: tuple[np.ndarray, np.ndarray, np.ndarray],
             size: int) -> tuple[np.ndarray, np.ndarray]:
    """Zero-mean, unit-norm patch samples of camera ``c`` at ``level``.

    ``geometry = (P, A, B)``: P (n, D, 3) patch centres per candidate, A and B (n, 3) the tangent
    steps between neighbouring samples, mm. Returns (n, D, size^2) float32 normalised samples and
    (n, D) grey standard deviations of the raw samples.
    """
    P, A, B = geometry
    cam = views.cameras[c]
    n, D = P.shape[:2]
    s = 0.5**level
    uv = (cam.project(P.reshape(-1, 3))[0].reshape(n, D, 2) * s).astype(np.float32)
    mid = P[:, D // 2]
    ja = (0.5 * s * (cam.project(mid + A)[0] - cam.project(mid - A)[0])).astype(np.float32)
    jb = (0.5 * s * (cam.project(mid + B)[0] - cam.project(mid - B)[0])).astype(np.float32)
    r = np.arange(size, dtype=np.float32) - np.float32((size - 1) / 2)
    ga, gb = np.repeat(r, size), np.tile(r, size)
    # float32 positions: 1e-4 px at 1000 px, far below what the search resolves.
    x = uv[..., 0, None] + (ga * ja[:, 0:1] + gb * jb[:, 0:1])[:, None, :]
    y = uv[..., 1, None] + (ga * ja[:, 1:2] + gb * jb[:, 1:2])[:, None, :]
    v = views.sample(c, level, x, y)
    v -= v.mean(axis=-1, keepdims=True)
    norm = np.sqrt(np.einsum("ndk,ndk->nd", v, v))
    v /= np.maximum(norm, 1e-12)[..., None]
    return v, norm / np.sqrt(size * size)


def _peaks(scores: np.ndarray, search: Search, patch: PatchOptions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-step peak of each row of ``scores`` (n, D): offset (mm, relative), peak score, confidence."""
    n, D = scores.shape
    k = np.argmax(scores, axis=1)
    rows = np.arange(n)
    inner = (k > 0) & (k < D - 1)
    kc = np.clip(k, 1, D - 2)
    s0, s1, s2 = scores[rows, kc - 1], scores[rows, kc], scores[rows, kc + 1]
    curv = s0 - 2.0 * s1 + s2
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(inner & (curv < 0), 0.5 * (s0 - s2) / curv, 0.0)
    frac = np.clip(frac, -0.5, 0.5)
    step = search.deltas[1] - search.deltas[0]
    peak = scores[rows, k]
    conf = np.clip((peak - patch.min_ncc) / (1.0 - patch.min_ncc), 0.0, 1.0) * np.where(inner, 1.0, patch.edge_weight)
    return search.deltas[k] + frac * step, peak, conf

"""The UV atlas and its rasterisation: for every texel, the triangle that covers it and where.

The atlas is the generic model's xatlas parametrisation (``GenericModel.UV``, ``.FUV``, computed
once when the model card is built: :func:`workbench.generic.builder.uv_atlas`) and reused for
every individual, so textures of different people line up texel for texel (paper Sec. 2.3, a predefined triangle layout; docs/method.md#texture-atlas).

Conventions
-----------
- ``UV`` is in [0, 1]^2 with v up (OBJ's convention). Texel ``(row i, col j)`` of an ``R x R``
  texture has its centre at ``u = (j + 0.5) / R``, ``v = 1 - (i + 0.5) / R``: row 0 is the top of
  the PNG, as every OBJ viewer reads it.
- A texel belongs to the triangle that contains its *centre*. The atlas is rasterised by casting
  one ray per texel centre down onto the flattened mesh ``(u, v, 0)`` in :class:`RayScene`
  (Embree), so every texel whose centre lies in a chart gets exactly one triangle (no loop over
  texels or triangles, and the same ray caster as every other query). Texels whose centre lies
  in no triangle are gutter texels; :func:`workbench.texture.bake.pad` fills them.

See also: :mod:`workbench.texture.visibility`, :mod:`workbench.texture.bake`.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from workbench.core.mesh import vertex_normals
from workbench.core.rayscene import RayScene


@dataclass(frozen=True)
class TexelCoverage:
    """Which triangle covers each texel of an ``R x R`` texture, and where.

    Attributes
    ----------
    resolution : int
        R, texels per side.
    tri : (R, R) int64
        Triangle index per texel, -1 for a gutter texel.
    bary : (R, R, 3) float32
        Barycentric weights ``(w0, w1, w2)`` of the texel centre in its triangle (0 in gutters),
        ``p = w0 V[F[t, 0]] + w1 V[F[t, 1]] + w2 V[F[t, 2]]``.
    """

    resolution: int
    tri: np.ndarray
    bary: np.ndarray

    @property
    def covered(self) -> np.ndarray:
        """(R, R) bool: the texel centre lies in a chart."""
        return self.tri >= 0

    def flat(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Covered texels as flat arrays: ``index`` (M,) into ``R*R``, ``tri`` (M,), ``bary`` (M, 3)."""
        idx = np.flatnonzero(self.tri.reshape(-1) >= 0)
        return idx, self.tri.reshape(-1)[idx], self.bary.reshape(-1, 3)[idx]


_RASTER_CHUNK = 1 << 20
"""Texels cast per block by :func:`rasterize`."""

_CACHE: OrderedDict[tuple, TexelCoverage] = OrderedDict()
_CACHE_SIZE = 2
_CACHE_MAX_RESOLUTION = 4096
"""The last :data:`_CACHE_SIZE` rasterisations up to this resolution are kept (read-only): every
bake of one atlas at one resolution (a run's bake, its evaluation's comparison bakes) shares one."""


def texel_centers(resolution: int, rows: tuple[int, int] | None = None) -> np.ndarray:
    """(R*R, 2) float64 ``(u, v)`` of every texel centre, row-major (row 0 = top, v near 1);
    ``rows = (r0, r1)``: only the texel rows r0..r1-1, ((r1-r0)*R, 2)."""
    R = int(resolution)
    r0, r1 = rows or (0, R)
    c = (np.arange(R) + 0.5) / R
    out = np.empty((r1 - r0, R, 2))
    out[..., 0] = c[None, :]
    out[..., 1] = (1.0 - c[r0:r1])[:, None]
    return out.reshape(-1, 2)


def uv_to_texel(uv: np.ndarray, resolution: int) -> np.ndarray:
    """(N, 2) texture coordinates -> (N, 2) continuous texel coordinates ``(col, row)``
    (0, 0 = centre of the top-left texel), the pixel convention of the images."""
    uv = np.asarray(uv, dtype=np.float64)
    return np.column_stack([uv[:, 0] * resolution - 0.5, (1.0 - uv[:, 1]) * resolution - 0.5])


def rasterize(UV: np.ndarray, FUV: np.ndarray, resolution: int) -> TexelCoverage:
    """Rasterise the atlas: for every texel centre, the covering triangle and its barycentrics.

    One ray per texel is cast straight down onto the flattened atlas mesh ``(u, v, 0)``.

    Parameters
    ----------
    UV : (#T, 2) texture coordinates in [0, 1], FUV : (#F, 3) per-triangle indices into ``UV``.
    resolution : R, texels per side.

    Returns
    -------
    :class:`TexelCoverage` with ``tri`` (R, R) and ``bary`` (R, R, 3), read-only when cached.
    """
    R = int(resolution)
    UV = np.asarray(UV, dtype=np.float64)
    FUV = np.asarray(FUV)
    key = (R, hashlib.sha256(UV.tobytes()).hexdigest(), hashlib.sha256(FUV.astype(np.int64).tobytes()).hexdigest(), FUV.shape)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    cov = _rasterize(UV, FUV, R)
    if R <= _CACHE_MAX_RESOLUTION:
        cov.tri.setflags(write=False)
        cov.bary.setflags(write=False)
        _CACHE[key] = cov
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return cov


def _rasterize(UV: np.ndarray, FUV: np.ndarray, R: int) -> TexelCoverage:
    """:func:`rasterize` without the cache."""
    scene = RayScene(np.column_stack([UV, np.zeros(len(UV))]), np.asarray(FUV))
    tri = np.empty(R * R, dtype=np.int64)
    bary = np.zeros((R * R, 3), dtype=np.float32)
    rows = max(1, _RASTER_CHUNK // R)  # blocks of rows: the ray buffers stay small at any R
    for r0 in range(0, R, rows):
        r1 = min(R, r0 + rows)
        origins = np.ones(((r1 - r0) * R, 3), dtype=np.float32)
        origins[:, :2] = texel_centers(R, (r0, r1))
        hits = scene.cast(origins, np.array([0.0, 0.0, -1.0], dtype=np.float32))
        tri[r0 * R : r1 * R] = hits.prim
        h = hits.hit
        b = bary[r0 * R : r1 * R]
        b[h, 1:] = hits.bary[h]
        b[h, 0] = 1.0 - b[h, 1] - b[h, 2]
    return TexelCoverage(R, tri.reshape(R, R), bary.reshape(R, R, 3))


def surface_samples(V: np.ndarray, F: np.ndarray, tri: np.ndarray, bary: np.ndarray, VN: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Surface points and normals of texels on the (fitted) mesh.

    Parameters
    ----------
    V : (#V, 3) vertex positions, mm; F : (#F, 3) triangles (the atlas' triangle order).
    tri : (M,) triangle per texel (all >= 0); bary : (M, 3) barycentric weights.
    VN : optional (#V, 3) vertex normals (default :func:`workbench.core.mesh.vertex_normals`).

    Returns
    -------
    P : (M, 3) float32 surface points, mm (the ray caster's precision: 1e-5 mm at 200 mm).
    N : (M, 3) float32 unit interpolated (smooth) normals, for viewing-angle weights.
    (The back-face test of Eq. (6) uses the face normals, :func:`workbench.core.mesh.face_normals`, per triangle.)
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if VN is None:
        VN = vertex_normals(V, F)
    bary = np.asarray(bary, dtype=np.float32)
    P = interpolate(V, F, tri, bary)
    N = interpolate(VN, F, tri, bary)
    N /= np.maximum(np.sqrt(np.einsum("md,md->m", N, N)), 1e-30)[:, None]
    return P, N


def interpolate(A: np.ndarray, F: np.ndarray, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(M, d) barycentric interpolation of per-vertex values A (#V, d) at (tri (M,), bary (M, 3));
    float32 (the precision of the texel buffers)."""
    A = np.asarray(A, dtype=np.float32)
    b = np.asarray(bary, dtype=np.float32)
    F = np.asarray(F)
    out = np.take(A, np.take(F[:, 0], tri), axis=0) * b[:, 0:1]  # one corner at a time: (M,) index temporaries
    out += np.take(A, np.take(F[:, 1], tri), axis=0) * b[:, 1:2]
    out += np.take(A, np.take(F[:, 2], tri), axis=0) * b[:, 2:3]
    return out

"""The paper's modified interpolation (silhouette warp), Sec. 2.3 (docs/method.md#silhouette-warp).

Where the fitted model does not follow the head outline exactly, projected vertices near the
outline fall on the background, and background colours leak into the texture. The fix: take
the convex hull of the projected vertices, use the hull vertices as source points, find for each
the closest point of the head mask's outline, and warp all projected vertices with the 2D
version of the RBF with affine term of Sec. 2.2 (Eq. (2)-(5), the same solver as the fit stage:
:func:`workbench.core.rbf.rbf_fit`), sources to outline points, reference points kept in place.

Choices the paper leaves open
-----------------------------
* **Outline**: the external contours of the mask (``cv2.findContours``, ``RETR_EXTERNAL``, every
  boundary pixel, ``CHAIN_APPROX_NONE``); nearest points by a k-d tree.
* **Reference points**: a regular grid of points inside the hull, kept only where they lie at
  least ``band`` pixels inside the hull boundary, with ``band = band_frac * r_eq`` and
  ``r_eq = sqrt(hull area / pi)`` (the radius of the disc of the hull's area); grid spacing
  ``band``. The warp therefore acts in a band of width ``band`` along the silhouette and is
  (close to) the identity inside it, where the fit is trusted. Default ``band_frac = 0.1``:
  a wider band cuts more leakage of a misfit model but also smears correctly registered
  texture of a good fit; 0.1 cuts most of the leakage of both at almost no held-out cost
  (the texture stage's ``warp_on`` / ``warp_off`` and ``misfit`` figures measure it).
* **Displacement cap**: a source moves at most ``max_shift_frac * band`` towards its outline
  point; a larger gap (a missing or wrong mask, a grossly misfit model) would fold the map
  across the reference points. The cap and the number of capped sources are reported.
* **Kernel**: the thin-plate spline ``r^2 log r`` by default (the biharmonic kernel in 2D),
  exact interpolation (``smoothing = 0``); any kernel of :mod:`workbench.core.rbf` works.
* **Sources that are not silhouettes**: vertices of card regions the mask does not outline
  (the stage passes the ``neck`` region: a head mask ends in a cut across the neck, which is no
  silhouette of the head) may be excluded as sources; they are not held in place either, so the
  neck follows the warp of its neighbours.
* **Where it applies**: the warp is fitted and evaluated on the projected *vertices*; a texel
  moves by the barycentric interpolation of its triangle's vertex displacements (so texture is
  still mapped triangle by triangle, as in the paper), see :func:`texel_displacement`.

See also: :mod:`workbench.texture.bake`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from workbench.core.rbf import RBF, rbf_fit
from workbench.texture.atlas import interpolate


@dataclass(frozen=True)
class SilhouetteWarp:
    """A fitted 2D silhouette warp (pixels to pixels).

    Attributes
    ----------
    sources : (S, 2) hull vertices, px.  targets : (S, 2) where they go (outline points, capped), px.
    references : (G, 2) points kept in place, px.  band_px : width of the band the warp acts in.
    capped : number of sources whose displacement was capped.  rbf : the fitted 2D RBF.
    """

    sources: np.ndarray
    targets: np.ndarray
    references: np.ndarray
    band_px: float
    capped: int
    rbf: RBF

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """Warp pixel positions (N, 2) -> (N, 2); NaN rows stay NaN."""
        uv = np.asarray(uv, dtype=np.float64)
        out = uv.copy()
        ok = np.all(np.isfinite(uv), axis=1)
        out[ok] = self.rbf(uv[ok])
        return out


def mask_outline(mask: np.ndarray) -> np.ndarray:
    """(K, 2) float64 ``(x, y)`` pixel positions of every boundary pixel of the mask's external
    contours (``cv2.findContours``); empty (0, 2) for an empty mask."""
    contours, _ = cv2.findContours(np.ascontiguousarray(mask, dtype=np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2))
    return np.concatenate([c.reshape(-1, 2) for c in contours]).astype(np.float64)


def hull_vertices(uv: np.ndarray) -> np.ndarray:
    """(S,) indices into ``uv`` (N, 2) of the convex hull's vertices, counter-clockwise
    (scipy's Qhull); NaN rows are ignored."""
    ok = np.flatnonzero(np.all(np.isfinite(uv), axis=1))
    return ok[ConvexHull(uv[ok]).vertices]


def _polygon_inside_distance(poly: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Distance (N,) of points X (N, 2) to the boundary of the convex CCW polygon ``poly`` (S, 2),
    negative outside."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    e = b - a  # (S, 2)
    rel = X[:, None, :] - a[None, :, :]  # (N, S, 2)
    cross = e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]
    inside = np.all(cross >= 0, axis=1)
    s = np.clip(np.einsum("nsk,sk->ns", rel, e) / np.maximum(np.einsum("sk,sk->s", e, e), 1e-300), 0, 1)
    d = np.linalg.norm(rel - s[..., None] * e[None], axis=2).min(axis=1)
    return np.where(inside, d, -d)


def reference_grid(poly: np.ndarray, band_px: float) -> np.ndarray:
    """(G, 2) grid points (spacing ``band_px``) at least ``band_px`` inside the convex CCW polygon
    ``poly`` (S, 2); the hull's centroid alone when the polygon is too thin for a grid."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    xs = np.arange(lo[0] + band_px, hi[0] - band_px + 1e-9, band_px)
    ys = np.arange(lo[1] + band_px, hi[1] - band_px + 1e-9, band_px)
    if len(xs) and len(ys):
        gx, gy = np.meshgrid(xs, ys)
        G = np.column_stack([gx.ravel(), gy.ravel()])
        G = G[_polygon_inside_distance(poly, G) >= band_px]
        if len(G):
            return G
    return poly.mean(axis=0, keepdims=True)


def fit_silhouette_warp(
    uv: np.ndarray,
    mask: np.ndarray,
    band_frac: float = 0.1,
    max_shift_frac: float = 0.75,
    kernel: str = "thin_plate",
    smoothing: float = 0.0,
    candidates: np.ndarray | None = None,
) -> SilhouetteWarp:
    """Fit the silhouette warp of one view.

    Parameters
    ----------
    uv : (N, 2) projected vertices of the fitted mesh in this view, px (NaN: behind the camera).
    mask : (H, W) bool head mask of the view.
    band_frac : width of the warped band as a fraction of the hull's equivalent radius.
    max_shift_frac : cap on a source's displacement, as a fraction of the band.
    kernel, smoothing : of the 2D RBF (:func:`workbench.core.rbf.rbf_fit`).
    candidates : optional (N,) bool, the vertices that may be sources (default: all). Hull
        vertices outside it are neither sources nor references: they follow the warp.

    Returns
    -------
    :class:`SilhouetteWarp`; ``warp(hull vertex) == its (capped) outline point`` and
    ``warp(reference) == reference`` (exact interpolation, Eq. (2)-(5) in 2D).
    """
    outline = mask_outline(mask)
    if len(outline) == 0:
        raise ValueError("silhouette warp: the head mask is empty")
    h = hull_vertices(uv)
    poly = uv[h]  # Qhull returns 2D hull vertices counter-clockwise in (x, y)
    src = poly if candidates is None else uv[h[np.asarray(candidates, dtype=bool)[h]]]
    if len(src) < 3:
        raise ValueError("silhouette warp: fewer than 3 hull vertices may be sources")
    area = 0.5 * abs(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1]))
    band = band_frac * np.sqrt(area / np.pi)
    _, j = cKDTree(outline).query(src)
    dst = outline[j]
    shift = dst - src
    length = np.linalg.norm(shift, axis=1)
    cap = max_shift_frac * band
    over = length > cap
    shift[over] *= (cap / length[over])[:, None]
    dst = src + shift
    ref = reference_grid(poly, band)
    rbf = rbf_fit(np.vstack([src, ref]), np.vstack([dst, ref]), kernel=kernel, smoothing=smoothing)
    return SilhouetteWarp(src, dst, ref, float(band), int(over.sum()), rbf)


def vertex_displacement(warp: SilhouetteWarp, uv: np.ndarray) -> np.ndarray:
    """(N, 2) displacement ``warp(uv) - uv`` of projected vertices, 0 where ``uv`` is NaN."""
    d = warp(uv) - uv
    d[~np.all(np.isfinite(d), axis=1)] = 0.0
    return d


def texel_displacement(D: np.ndarray, F: np.ndarray, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(M, 2) float32 texel displacement (px): barycentric interpolation of vertex displacements ``D`` (#V, 2)
    over the texel's triangle ``F[tri]`` (tri (M,), bary (M, 3))."""
    return interpolate(D, F, tri, bary)

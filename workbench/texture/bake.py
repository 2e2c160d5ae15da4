"""Multi-view texture baking into the UV atlas: projection, sampling, blending, seam padding.

For every texel of the atlas (:func:`workbench.texture.atlas.rasterize`) the surface point on
the fitted mesh is found, and its position in every view is the barycentric interpolation of its
triangle's vertices projected with the camera's distortion (``Camera.project``): texture is
mapped triangle by triangle, as in the paper (an affine map per triangle; for millimetre
triangles the difference from projecting every texel is a few hundredths of a pixel). The image
is sampled bilinearly where the point is visible (:mod:`.visibility`: Eq. (6)
back faces, Embree occlusion rays, image bounds) and, optionally, inside the head mask. With the
silhouette warp (:mod:`.silhouette`) the sample position is the warped projection.

Choices the paper leaves open (how views are blended per texel)
---------------------------------------------------------------
* **Weight of a view** at a texel: ``w = cos(theta)^angle_power * max(f_mask * f_depth, w_min)``
  where ``theta`` is the angle between the smooth surface normal and the direction to the camera
  centre, ``f_mask = clip(d_mask / feather_px, 0, 1)`` with ``d_mask`` the distance of the
  (warped) sample position to the head mask's outline (0 outside) and ``f_depth`` the same for
  the distance of the (unwarped) projection to the nearest depth discontinuity of the fitted
  mesh in that view (its silhouette, or a jump of more than ``depth_jump_mm`` between
  neighbouring pixels of its depth map). Feathering hides the seams where one view takes over
  from another and keeps the unreliable pixels at occlusion and mask edges out of the blend;
  ``w_min`` keeps a texel that only one view sees near an edge.
* **Modes**: ``weighted`` (normalised weighted mean of all valid views) and ``best_view`` (the
  view of largest weight alone: sharper, visible seams between views).
* **Holes** (chart texels no view sees) and **gutters** (texels outside every chart) are filled
  by the colour of the nearest sampled texel (:func:`pad`, OpenCV's labelled distance
  transform), so bilinear lookups and every mip level stay free of background seams.
* **Confidence map**: per texel the largest view weight (0 = unseen), and the source view
  (index of that view, -1 unseen).
* **Background leakage** (the figure the silhouette warp reduces): over all (texel, view) pairs
  whose unwarped projection lies within ``leak_band_px`` of the fitted mesh's silhouette in that
  view and which pass the visibility tests, the fraction whose sample position falls more than
  ``LEAK_TOL_PX`` outside the head mask. It is measured *before* the mask test, which would
  otherwise hide leakage by dropping those samples (and the texture they would have given).

Memory: every view is blended into running per-texel sums (weighted colour, weight sum, best
weight and its view and colour) as soon as it is sampled, in view order (so the floating-point
sums, and the output, do not depend on thread timing), and its samples are then dropped: the
peak holds the atlas-sized buffers plus the views in flight (two), whatever the number of views
or of variants baked together.

See also: :mod:`workbench.texture.atlas`, :mod:`workbench.texture.visibility`,
:mod:`workbench.texture.silhouette`, :mod:`workbench.texture.viewmaps` (per-view image maps).
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from pydantic import BaseModel, ConfigDict, Field

from workbench.core.camera import Camera, projected_box
from workbench.core.figures import round_figure
from workbench.core.mesh import face_normals
from workbench.core.rbf import KERNELS
from workbench.core.rayscene import RayScene
from workbench.texture.atlas import TexelCoverage, interpolate, rasterize, surface_samples
from workbench.texture.silhouette import fit_silhouette_warp, texel_displacement, vertex_displacement
from workbench.texture.viewmaps import depth_map, discontinuity_distance, sample_bilinear, signed_mask_distance
from workbench.texture.visibility import backfacing, visible


LEAK_TOL_PX = 1.0
"""A sample counts as background leakage when it lies more than this outside the mask outline
(the mask's own pixel quantisation puts exact samples up to half a pixel outside)."""


@dataclass(frozen=True)
class View:
    """One calibrated photograph: camera, RGB image (H, W, 3) uint8, head mask (H, W) bool or None."""

    camera: Camera
    image: np.ndarray
    mask: np.ndarray | None = None


WarpKernel = Literal[tuple(KERNELS)]  # type: ignore[valid-type]


class BakeOptions(BaseModel):
    """Parameters of :func:`bake`; the texture stage's config holds one as its ``bake`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    resolution: int = Field(2048, ge=64, le=8192, description="texture size, texels per side")
    mode: Literal["weighted", "best_view"] = Field("weighted", description="blend all valid views by weight, or take the best view per texel")
    silhouette_warp: bool = Field(True, description="the paper's modified interpolation: warp projections onto the head mask outline")
    mask_test: bool = Field(True, description="reject samples that fall outside the view's head mask")
    angle_power: float = Field(2.0, ge=0, description="view weight ~ cos(viewing angle)^angle_power")
    feather_px: float = Field(6.0, gt=0, description="weights ramp from 0 to 1 over this distance from mask edges and depth discontinuities, px")
    depth_jump_mm: float = Field(10.0, gt=0, description="neighbouring depths differing by more than this are a depth discontinuity, mm")
    w_min: float = Field(1e-3, gt=0, le=1, description="smallest edge factor of a view's weight: a texel only one view sees near an edge keeps that view")
    leak_band_px: float = Field(6.0, gt=0, description="background leakage is counted for samples within this distance of the mesh silhouette, px")
    occlusion_eps_mm: float = Field(0.05, gt=0, description="occlusion rays start this far off the surface, mm")
    warp_band_frac: float = Field(0.1, gt=0, le=1, description="silhouette warp band width / the hull's equivalent radius")
    warp_kernel: WarpKernel = Field("thin_plate", description="kernel of the 2D silhouette RBF (workbench.core.rbf)")
    pad: bool = Field(True, description="fill atlas gutters and holes outward from the charts (no seams in mip-mapped renders)")


@dataclass
class Bake:
    """The result of :func:`bake`.

    Attributes
    ----------
    texture : (R, R, 3) uint8 RGB, row 0 = top (v = 1); padded when ``BakeOptions.pad``.
    sampled : (R, R) bool texels that received colour from at least one view.
    covered : (R, R) bool texels whose centre lies in a chart.
    source : (R, R) int16 index of the view of largest weight, -1 where unseen.
    confidence : (R, R) float32 largest view weight in [0, 1], 0 where unseen.
    stats : dict of JSON-able figures (per view and totals).
    """

    texture: np.ndarray
    sampled: np.ndarray
    covered: np.ndarray
    source: np.ndarray
    confidence: np.ndarray
    stats: dict = field(default_factory=dict)


def pad(texture: np.ndarray, sampled: np.ndarray) -> np.ndarray:
    """Fill every unsampled texel with the colour of the nearest sampled texel.

    Parameters
    ----------
    texture : (R, R, C) texture; sampled : (R, R) bool texels that hold colour.

    Returns
    -------
    (R, R, C) copy with gutters and holes filled outward from the charts. The nearest sampled
    texel comes from OpenCV's labelled distance transform (``DIST_LABEL_PIXEL``: each sampled
    texel is its own label, numbered in raster order), exact to about a texel, deterministic.
    """
    if sampled.all() or not sampled.any():
        return texture.copy()
    _, labels = cv2.distanceTransformWithLabels((~sampled).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5, labelType=cv2.DIST_LABEL_PIXEL)
    flat = texture.reshape(-1, texture.shape[-1])[np.flatnonzero(sampled)]
    return flat[labels.reshape(-1) - 1].reshape(texture.shape)


GEOMETRY_FIELDS = ("resolution", "occlusion_eps_mm", "depth_jump_mm", "feather_px", "leak_band_px")
"""Options that shape what a view sees; variants baked together (:func:`bake_variants`) share them."""


@dataclass(frozen=True)
class ViewGeometry:
    """What one view sees of the texels, whatever the warp and the blend.

    Attributes
    ----------
    sel : (K,) int64 indices of the visible texels (Eq. (6), occlusion, image bounds).
    uv : (K, 2) float32 their unwarped positions, px.  uvV : (#V, 2) projected vertices, px.
    geo : (K, 2) float32 distance to the mesh's silhouette and to its nearest depth discontinuity, px.
    cos : (K,) float32 cosine of the viewing angle (smooth normal vs direction to the camera).
    n_front : number of front-facing texels (occlusion rays cast at most).
    """

    sel: np.ndarray
    uv: np.ndarray
    uvV: np.ndarray
    geo: np.ndarray
    cos: np.ndarray
    n_front: int


def view_geometry(
    scene: RayScene, view: View, P: np.ndarray, N: np.ndarray, front: np.ndarray, tri: np.ndarray, bary: np.ndarray, o: BakeOptions
) -> ViewGeometry:
    """Visibility, unwarped positions, edge distances and viewing angles of the texels in a view.

    Parameters
    ----------
    scene : the fitted mesh. view : the photograph. P, N : (M, 3) texel points and smooth
    normals. front : (M,) bool not back-facing (Eq. (6)). tri, bary : (M,), (M, 3) the texels'
    triangles and barycentrics. o : options (:data:`GEOMETRY_FIELDS`).
    """
    cam = view.camera
    img = np.asarray(view.image)
    if img.shape[:2] != (cam.height, cam.width):
        raise ValueError(f"view {cam.name}: image is {img.shape[1]}x{img.shape[0]}, camera {cam.width}x{cam.height}")
    uvV, _ = cam.project(scene.V)  # the triangle-by-triangle mapping: vertices are projected
    sel, uv = visible(scene, cam, P, front, o.occlusion_eps_mm, texel_uv=lambda i: interpolate(uvV, scene.F, tri[i], bary[i]))
    box = projected_box(uvV, cam, margin=int(np.ceil(o.feather_px + o.leak_band_px)) + 2)
    sil_d, disc_d = discontinuity_distance(depth_map(scene, cam, box), o.depth_jump_mm)
    geo = sample_bilinear(np.dstack([sil_d, disc_d]), uv)
    to_cam = cam.center - P[sel]
    cos = np.einsum("md,md->m", N[sel], to_cam) / np.sqrt(np.einsum("md,md->m", to_cam, to_cam))
    return ViewGeometry(sel, uv, uvV, geo, cos.astype(np.float32), int(front.sum()))


def view_samples(
    scene: RayScene, view: View, g: ViewGeometry, tri: np.ndarray, bary: np.ndarray, o: BakeOptions,
    not_silhouette: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Colour samples and blend weights of one view at its visible texels ``g.sel``.

    Parameters
    ----------
    scene : the fitted mesh (its ``V``, ``F`` carry the warp). view : the photograph.
    g : the view's :class:`ViewGeometry`. tri, bary : (M,), (M, 3) all texels' triangles and
    barycentrics. o : options. not_silhouette : optional (#V,) bool vertices whose outline is
    not a head silhouette (no warp sources; their triangles' texels are left out of the
    leakage figure).

    Returns
    -------
    colour : (K, 3) float32 bilinear samples; weight : (K,) float32 blend weights (0 where the
    sample is rejected); info : dict of figures.
    """
    cam, sel, uv = view.camera, g.sel, g.uv
    info: dict = {"camera": cam.name, "visible_texels": int(len(sel))}
    uvs = uv
    if o.silhouette_warp and view.mask is not None and np.all(np.isfinite(g.uvV), axis=1).sum() >= 3 and len(sel):
        cand = None if not_silhouette is None else ~not_silhouette
        warp = fit_silhouette_warp(g.uvV, view.mask, band_frac=o.warp_band_frac, kernel=o.warp_kernel, candidates=cand)
        uvs = uv + texel_displacement(vertex_displacement(warp, g.uvV), scene.F, tri[sel], bary[sel])
        info |= {"warp_sources": int(len(warp.sources)), "warp_references": int(len(warp.references)),
                 "warp_capped": warp.capped, "warp_band_px": round(warp.band_px, 3),
                 "warp_max_shift_px": round_figure(np.linalg.norm(warp.targets - warp.sources, axis=1).max(), 3)}
    # Geometry layers at the unwarped projection (g.geo), photo layers at the (warped) sample position.
    layers = [np.asarray(view.image).astype(np.float32)]
    if view.mask is not None:
        layers.append(signed_mask_distance(view.mask)[..., None])
    s = sample_bilinear(np.concatenate(layers, axis=2), uvs)
    ok = cam.in_image(uvs)
    f = np.clip(g.geo[:, 1] / o.feather_px, 0, 1)
    if view.mask is not None:
        in_m = s[:, 3] >= 0.0  # the nearest pixel is inside the mask
        near = ok & (g.geo[:, 0] <= o.leak_band_px)
        if not_silhouette is not None:
            near &= ~np.any(not_silhouette[scene.F], axis=1)[tri[sel]]  # per face, then per texel: no (K, 3) temporary
        info |= {"near_silhouette": int(near.sum()), "leaked": int(np.sum(near & (s[:, 3] < -LEAK_TOL_PX - 0.5)))}
        f *= np.clip(s[:, 3] / o.feather_px, 0, 1)
        if o.mask_test:
            ok &= in_m
    w = (np.clip(g.cos, 0, 1) ** o.angle_power * np.maximum(f, o.w_min)).astype(np.float32)
    w[~ok] = 0.0
    info["sampled_texels"] = int(np.sum(w > 0))
    return s[:, :3], w, info


def bake(
    V: np.ndarray,
    F: np.ndarray,
    UV: np.ndarray,
    FUV: np.ndarray,
    views: list[View],
    options: BakeOptions = BakeOptions(),
    coverage: TexelCoverage | None = None,
    not_silhouette: np.ndarray | None = None,
) -> Bake:
    """Bake the texture of a mesh from calibrated views.

    Parameters
    ----------
    V : (#V, 3) fitted mesh vertices, mm; F : (#F, 3) triangles.
    UV : (#T, 2) atlas texture coordinates, FUV : (#F, 3) (the generic model's atlas).
    views : the photographs (:class:`View`).
    options : :class:`BakeOptions`.
    coverage : a precomputed :func:`~workbench.texture.atlas.rasterize` of the atlas at
        ``options.resolution`` (it depends on the atlas only; reuse it across bakes).
    not_silhouette : optional (#V,) bool vertices whose image outline is not a head silhouette
        (e.g. the card's ``neck`` region, where head masks end in a cut): never silhouette-warp
        sources, and their triangles' texels are left out of the leakage figure.

    Returns
    -------
    :class:`Bake`.
    """
    return bake_variants(V, F, UV, FUV, views, [options], coverage, not_silhouette)[0]


def bake_variants(
    V: np.ndarray,
    F: np.ndarray,
    UV: np.ndarray,
    FUV: np.ndarray,
    views: list[View],
    variants: list[BakeOptions],
    coverage: TexelCoverage | None = None,
    not_silhouette: np.ndarray | None = None,
) -> list[Bake]:
    """:func:`bake` with several option sets that differ only in warp, blend, mask test or padding
    (equal :data:`GEOMETRY_FIELDS`): visibility rays and depth maps are computed once."""
    if not variants:
        return []
    o0 = variants[0]
    for o in variants[1:]:
        bad = [f for f in GEOMETRY_FIELDS if getattr(o, f) != getattr(o0, f)]
        if bad:
            raise ValueError(f"bake variants must share {', '.join(bad)}")
    R = int(o0.resolution)
    if not_silhouette is not None and not np.any(not_silhouette):
        not_silhouette = None
    cov = coverage if coverage is not None else rasterize(UV, FUV, R)
    if cov.resolution != R:
        raise ValueError(f"coverage is {cov.resolution}^2, options ask for {R}^2")
    idx, tri, bary = cov.flat()
    covered = cov.covered
    del cov, coverage  # unless the caller or the rasterisation cache keeps the coverage, its (R, R) buffers are freed here
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    P, N = surface_samples(V, F, tri, bary)
    NF, V0 = face_normals(V, F), V[F[:, 0]]
    scene = RayScene(V, F)

    # Views are sampled two at a time (NumPy and Embree release the GIL) and blended one at a
    # time, in view order, into each variant's running sums (:class:`_Blend`): a view's samples
    # are dropped as soon as they are blended, so memory scales with one view, not all of them.
    # One query first: Open3D builds (commits) the BVH lazily, which must not race.
    scene.cast(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]))
    blends = [_Blend(o, len(idx)) for o in variants]
    turn = [0] * len(variants)  # per variant, the view whose turn it is to be blended
    cond = threading.Condition()
    failed = []

    def one(k: int, view: View) -> int:
        try:
            front = ~backfacing(NF, V0, view.camera.center)[tri]
            g = view_geometry(scene, view, P, N, front, tri, bary, o0)
            del front
            for i, o in enumerate(variants):
                colour, w, info = view_samples(scene, view, g, tri, bary, o, not_silhouette)
                with cond:
                    cond.wait_for(lambda: failed or turn[i] == k)
                    if failed:
                        return 0
                blends[i].add(k, g.sel, colour, w, info)  # views after k wait for turn[i] to move on
                del colour, w
                with cond:
                    turn[i] += 1
                    cond.notify_all()
            return g.n_front + view.camera.width * view.camera.height  # occlusion (upper bound) + depth-map rays
        except BaseException:
            with cond:
                failed.append(k)
                cond.notify_all()
            raise

    with ThreadPoolExecutor(max_workers=min(2, max(1, len(views)))) as pool:
        rays = sum(pool.map(one, range(len(views)), views))
    del P, N, tri, bary, scene  # the texel buffers are done with; only the running sums remain
    out = []
    while blends:  # each variant's sums are freed as soon as its maps are made
        out.append(blends.pop(0).finish(idx, covered, rays))
    return out


class _Blend:
    """Running blend of one variant's views: add the views' samples one at a time, in view order
    (``add``), then ``finish`` into the texture and its maps. Holds (M,) and (M, 3) float32 sums."""

    def __init__(self, o: BakeOptions, M: int):
        self.o = o
        self.acc = np.zeros((M, 3), dtype=np.float32) if o.mode == "weighted" else None
        self.wsum = np.zeros(M, dtype=np.float32) if o.mode == "weighted" else None
        self.best_w = np.zeros(M, dtype=np.float32)
        self.best_c = np.zeros((M, 3), dtype=np.float32) if o.mode == "best_view" else None
        self.source = np.full(M, -1, dtype=np.int16)
        self.leak_total = self.near_total = 0
        self.infos: list[dict] = []

    def add(self, k: int, sel: np.ndarray, col: np.ndarray, w: np.ndarray, info: dict) -> None:
        """Blend view ``k``'s samples: colour (K, 3) and weight (K,) at the texels ``sel`` (K,)."""
        if self.acc is not None:
            self.acc[sel] += w[:, None] * col
            self.wsum[sel] += w
        better = w > self.best_w[sel]
        bi = sel[better]
        self.best_w[bi] = w[better]
        if self.best_c is not None:
            self.best_c[bi] = col[better]
        self.source[bi] = k
        self.leak_total += info.get("leaked", 0)
        self.near_total += info.get("near_silhouette", 0)
        self.infos.append(info)

    def finish(self, idx: np.ndarray, covered: np.ndarray, rays: int) -> Bake:
        """The :class:`Bake` of the views added (``idx`` (M,) flat indices of the chart texels,
        ``covered`` (R, R) bool the chart texels)."""
        o, R, M = self.o, covered.shape[0], len(idx)
        best_w = self.best_w
        seen = best_w > 0
        if self.best_c is None:
            self.acc /= np.maximum(self.wsum, 1e-30)[:, None]
            best_c = self.acc
        else:
            best_c = self.best_c
        tex = np.zeros((R * R, 3), dtype=np.uint8)
        tex[idx] = np.clip(np.rint(best_c), 0, 255).astype(np.uint8)  # unseen texels: 0 (padded below)
        sampled = np.zeros(R * R, dtype=bool)
        sampled[idx[seen]] = True
        tex = tex.reshape(R, R, 3)
        sampled = sampled.reshape(R, R)
        if o.pad:
            tex = pad(tex, sampled)
        src = np.full(R * R, -1, dtype=np.int16)
        src[idx] = self.source
        conf = np.zeros(R * R, dtype=np.float32)
        conf[idx] = best_w
        stats = {
            "chart_texels": int(M),
            "sampled_fraction": float(seen.mean()) if M else 0.0,
            "bg_leak_fraction": float(self.leak_total / self.near_total) if self.near_total else 0.0,
            "rays": int(rays),
            "views": self.infos,
        }
        return Bake(tex, sampled, covered.copy(), src.reshape(R, R), conf.reshape(R, R), stats)

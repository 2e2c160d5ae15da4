"""Headless pictures of debug layers: meshes ray-cast, lines and points drawn with a depth test.

Meshes (:class:`~workbench.render.layers.MeshItem`) go into one
:class:`~workbench.render.raycast.Scene` and are rendered through the camera; lines and points
are projected with :meth:`Camera.project` (so lens distortion bends them exactly as it bends the
meshes) and drawn only where they are not behind the rendered surface: a sample is visible when
its camera depth is at most the depth buffer at its pixel plus ``depth_tol_mm`` (a landmark
behind the head is hidden; an edge lying on the surface is shown).

Choices: lines are sampled once per pixel (Chebyshev distance: no gaps) and drawn 1 px wide
(``line_px`` widens them); points are discs ``size_px`` across, drawn when their centre passes
the depth test; meshes are lit by a headlight (from just above and right of the camera, so
every view is lit, the back of the head and the camera pictures included); later layers draw
over earlier ones.
"""

from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.render.layers import Layer, LineItem, MeshItem, PointItem
from workbench.render.raycast import Scene, Surface
from workbench.render.views import bounding_sphere, orbit_camera

BACKGROUND = (32, 32, 40)


def framing_sphere(layers: Sequence[Layer]) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius (mm) of what a framing camera frames: the meshes of ``layers`` (all
    of their geometry if they have no mesh; the camera centres too with a ``cameras`` layer)."""
    pts = [it.V for L in layers for it in L.items if isinstance(it, MeshItem) and L.name != "cameras"]
    if any(L.name == "cameras" for L in layers) or not pts:
        pts += [it.P for L in layers for it in L.items if isinstance(it, (LineItem, PointItem)) and len(it.P) and L.name != "rays"]
    return bounding_sphere(np.vstack(pts)) if pts else (np.zeros(3), 100.0)


def framing_camera(layers: Sequence[Layer], size: tuple[int, int] = (800, 800), azimuth_deg: float = 20.0,
                   elevation_deg: float = 10.0) -> Camera:
    """An orbit camera (:func:`~workbench.render.views.orbit_camera`) framing :func:`framing_sphere`."""
    center, radius = framing_sphere(layers)
    return orbit_camera(center, radius, azimuth_deg, elevation_deg, size, name="snapshot")


def snapshot(layers: Sequence[Layer], camera: Camera, *, supersample: int = 2, depth_tol_mm: float = 2.0,
             line_px: int = 1, background: Sequence[int] = BACKGROUND) -> np.ndarray:
    """(H, W, 3) uint8 picture of ``layers`` seen by ``camera``.

    Parameters
    ----------
    layers : what to draw, in order. camera : any :class:`Camera` (rig or virtual).
    supersample : s x s colour rays per pixel for the meshes.
    depth_tol_mm : how far behind the surface a line or point sample may be and still show, mm.
    """
    surfaces = [Surface(it.V, it.F, texture=it.texture, UV=it.UV, FUV=it.FUV, vertex_colors=it.vertex_colors, color=it.color)
                for L in layers for it in L.items if isinstance(it, MeshItem)]
    H, W = camera.height, camera.width
    if surfaces:
        light = -camera.R[2] - 0.3 * camera.R[1] + 0.2 * camera.R[0]  # a headlight, a little above and right
        r = Scene(surfaces).render(camera, light_dir=light, supersample=supersample, background=background)
        img, depth = r.rgb.copy(), r.depth
    else:
        img = np.empty((H, W, 3), np.uint8)
        img[:] = background
        depth = np.full((H, W), np.inf)
    for L in layers:
        for it in L.items:
            if isinstance(it, LineItem):
                draw_lines(img, depth, camera, it.P, it.E, it.color, depth_tol_mm + it.xray_mm, line_px)
            elif isinstance(it, PointItem):
                draw_points(img, depth, camera, it.P, it.color, it.size_px, depth_tol_mm)
    return img


def visible(camera: Camera, depth: np.ndarray, X: np.ndarray, tol_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) int of points ``X (N, 3)`` and whether each is in the image and not behind the surface."""
    uv, z = camera.project(X)
    return _depth_test(camera, depth, uv, z, tol_mm)


def _depth_test(camera: Camera, depth: np.ndarray, uv: np.ndarray, z: np.ndarray, tol_mm: float) -> tuple[np.ndarray, np.ndarray]:
    ok = np.all(np.isfinite(uv), axis=1) & (z > 0)
    px = np.zeros((len(uv), 2), np.int64)
    px[ok] = np.rint(uv[ok]).astype(np.int64)
    ok &= (px[:, 0] >= 0) & (px[:, 0] < camera.width) & (px[:, 1] >= 0) & (px[:, 1] < camera.height)
    ok[ok] = z[ok] <= depth[px[ok, 1], px[ok, 0]] + tol_mm
    return px, ok


def draw_lines(img: np.ndarray, depth: np.ndarray, camera: Camera, P: np.ndarray, E: np.ndarray,
               color: Sequence[float], tol_mm: float, width_px: int = 1) -> None:
    """Draw segments ``P[E]`` into ``img`` (in place), sampled every pixel (Chebyshev), depth-tested.

    Without lens distortion a segment's image is a segment: samples are interpolated in the
    image, with ``1/z`` interpolated linearly (exact perspective depth). With distortion the
    samples are 3D points on the segment, each projected (lines bend as the meshes do).
    """
    if len(E) == 0:
        return
    P = np.asarray(P, dtype=np.float64)
    A, B = P[E[:, 0]], P[E[:, 1]]
    a, za = camera.project(A)
    b, zb = camera.project(B)
    front = (za > 0) & (zb > 0) & np.all(np.isfinite(a) & np.isfinite(b), axis=1)
    # Segments crossing behind the camera: sampled in 3D, a few hundred points.
    length = np.where(front, np.abs(b - a).max(axis=1, initial=0.0), 256.0)
    n = np.clip(np.ceil(length).astype(np.int64) + 1, 2, 20000)
    seg = np.repeat(np.arange(len(E)), n)
    s = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    s = s / (n[seg] - 1)
    if camera.dist.size == 0 or not np.any(camera.dist):
        ok = front[seg]
        uv = a[seg] + s[:, None] * (b[seg] - a[seg])
        with np.errstate(divide="ignore"):
            inv = 1.0 / za[seg] + s * (1.0 / zb[seg] - 1.0 / za[seg])
            z = np.where(ok, 1.0 / inv, -1.0)
        uv[~ok] = np.nan
        back = np.flatnonzero(~front)
        if back.size:  # exact 3D sampling for the few segments that leave the view frustum's front
            sel = np.isin(seg, back)
            uv[sel], z[sel] = camera.project(A[seg[sel]] + s[sel, None] * (B[seg[sel]] - A[seg[sel]]))
        px, ok = _depth_test(camera, depth, uv, z, tol_mm)
    else:
        px, ok = visible(camera, depth, A[seg] + s[:, None] * (B[seg] - A[seg]), tol_mm)
    _splat(img, px[ok], color, width_px)


def draw_points(img: np.ndarray, depth: np.ndarray, camera: Camera, P: np.ndarray, color: Sequence[float],
                size_px: int, tol_mm: float) -> None:
    """Draw discs ``size_px`` across at the visible projections of ``P (N, 3)`` (in place)."""
    if len(P) == 0:
        return
    px, ok = visible(camera, depth, np.asarray(P, dtype=np.float64), tol_mm)
    c = tuple(int(round(255 * x)) for x in color)
    for u, v in px[ok]:
        cv2.circle(img, (int(u), int(v)), max(1, size_px // 2), c, -1, lineType=cv2.LINE_8)


def _splat(img: np.ndarray, px: np.ndarray, color: Sequence[float], width_px: int) -> None:
    c = np.array([round(255 * x) for x in color], dtype=np.uint8)
    H, W = img.shape[:2]
    r = max(0, width_px - 1)
    for dy in range(-(r // 2), r - r // 2 + 1):
        for dx in range(-(r // 2), r - r // 2 + 1):
            u, v = px[:, 0] + dx, px[:, 1] + dy
            k = (u >= 0) & (u < W) & (v >= 0) & (v < H)
            img[v[k], u[k]] = c

"""Synthetic scenes for the refinement tests: a solid random texture, small camera rigs, a plane
grid and an icosphere, rendered with the project's ray caster (real renders, distortion included)."""

from __future__ import annotations

import numpy as np
import open3d as o3d

from workbench.core.mesh import face_cross
from workbench.render.raycast import render
from workbench.synth.three_views import view_camera


def noise_albedo(seed: int = 0, cells_mm=(0.9, 2.3), contrast: float = 0.3):
    """Solid texture: grey 0.5 plus hashed trilinear value noise of the given cell sizes (mm), one octave each."""
    tables = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(len(cells_mm), 1 << 20))

    def octave(P, cell, table):
        q = P / cell
        i = np.floor(q)
        w = q - i
        w = w * w * (3 - 2 * w)
        i = i.astype(np.int64)
        hx = (i[:, 0] * 73856093, (i[:, 0] + 1) * 73856093)
        hy = (i[:, 1] * 19349663, (i[:, 1] + 1) * 19349663)
        hz = (i[:, 2] * 83492791, (i[:, 2] + 1) * 83492791)
        wx, wy, wz = (1 - w[:, 0], w[:, 0]), (1 - w[:, 1], w[:, 1]), (1 - w[:, 2], w[:, 2])
        out = np.zeros(len(P))
        for a in (0, 1):
            for b in (0, 1):
                hab, wab = hx[a] ^ hy[b], wx[a] * wy[b]
                for c in (0, 1):
                    out += wab * wz[c] * table[(hab ^ hz[c]) & ((1 << 20) - 1)]
        return out

    def albedo(P):
        g = 0.5 + contrast / len(cells_mm) * sum(octave(P, c, t) for c, t in zip(cells_mm, tables))
        return np.repeat(np.clip(g, 0.02, 0.98)[:, None], 3, axis=1)

    return albedo


def rig(yaws=(-20.0, 0.0, 20.0), distance=600.0, size=320, f=1200.0, target=(0.0, 0.0, 0.0)):
    """OPENCV cameras (distorted) on a horizontal arc of ``distance`` mm around ``target``, +z in front."""
    out = []
    for i, yaw in enumerate(yaws):
        a = np.radians(yaw)
        c = np.asarray(target) + distance * np.array([np.sin(a), 0.1, np.cos(a)])
        out.append(view_camera(f"cam{i}", c, target, f=f, size=(size, size)))
    return out


def grid_plane(half_mm: float, spacing_mm: float, z: float = 0.0, half_y_mm: float | None = None):
    """A grid in the plane z (normal +z), |x| <= half_mm, |y| <= half_y_mm (default half_mm): V (n, 3), F (m, 3)."""
    t = np.arange(-half_mm, half_mm + 1e-9, spacing_mm)
    ty = t if half_y_mm is None else np.arange(-half_y_mm, half_y_mm + 1e-9, spacing_mm)
    n = len(t)
    xx, yy = np.meshgrid(t, ty)
    V = np.column_stack([xx.ravel(), yy.ravel(), np.full(xx.size, z)])
    a = (np.arange(len(ty) - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    F = np.vstack([np.column_stack([a, a + 1, a + n + 1]), np.column_stack([a, a + n + 1, a + n])])
    if np.mean(face_cross(V, F)[:, 2]) < 0:
        F = F[:, ::-1]
    return V, F


def icosphere(level: int, radius: float, center=(0.0, 0.0, 0.0)):
    """An icosphere of ``level`` midpoint subdivisions projected onto the sphere, outward winding."""
    m = o3d.geometry.TriangleMesh.create_icosahedron(1.0).subdivide_midpoint(level)
    V = np.asarray(m.vertices)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    F = np.asarray(m.triangles, dtype=np.int64)
    if np.einsum("ij,ij->", face_cross(V, F), V[F[:, 0]]) < 0:
        F = F[:, ::-1]
    return radius * V + np.asarray(center), F


def capture(V, F, cameras, albedo, gains=None):
    """RGB uint8 renders of (V, F) with the solid texture; ``gains`` (a, b) per camera change the
    exposure (``a * img + b``) so the views differ by more than the shading."""
    out = []
    for k, cam in enumerate(cameras):
        img = render(V, F, cam, albedo_fn=albedo, supersample=2, ambient=0.5).rgb.astype(np.float64)
        if gains is not None:
            img = gains[k][0] * img + gains[k][1]
        out.append(np.clip(np.rint(img), 0, 255).astype(np.uint8))
    return out

"""Small synthetic scenes for the texture tests: meshes with atlases, look-at cameras, and
photographs of a known surface colour by the workbench renderer (unlit)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from workbench.core.camera import Camera
from workbench.generic.builder import uv_atlas
from workbench.render.views import look_at

from tests.support.paths import ASSETS


ICT_OBJ = ASSETS / "ict_facekit" / "generic_neutral_mesh.obj"
ICT_SHELL = 14062  # vertices 0..14061: face, scalp, ears, neck, sockets (one connected shell)


def scene_camera(name: str, eye, target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), f: float = 800.0, size=(400, 400), dist=None) -> Camera:
    """A pinhole (or OPENCV with ``dist``) camera at ``eye`` looking at ``target`` (+y up)."""
    R, t = look_at(eye, target, up)
    W, H = size
    K = np.array([[f, 0, (W - 1) / 2], [0, f, (H - 1) / 2], [0, 0, 1]])
    if dist is None:
        return Camera(name, W, H, K, R, t)
    return Camera(name, W, H, K, R, t, dist=np.asarray(dist, dtype=np.float64), model="OPENCV")


def uv_sphere(radius: float = 100.0, n_lat: int = 32, n_lon: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-wound UV sphere (V (#V, 3) mm, F (#F, 3))."""
    th = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    T, Pp = np.meshgrid(th, ph, indexing="ij")
    ring = np.column_stack([np.sin(T).ravel() * np.cos(Pp).ravel(), np.cos(T).ravel(), np.sin(T).ravel() * np.sin(Pp).ravel()])
    V = np.vstack([[0, 1, 0], ring, [0, -1, 0]]) * radius
    F = []
    idx = lambda i, j: 1 + i * n_lon + (j % n_lon)
    for j in range(n_lon):
        F.append([0, idx(0, j + 1), idx(0, j)])
        F.append([len(V) - 1, idx(n_lat - 2, j), idx(n_lat - 2, j + 1)])
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b, c, d = idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1)
            F += [[a, b, d], [a, d, c]]
    F = np.array(F, dtype=np.int32)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    if np.mean(np.einsum("fd,fd->f", n, V[F].mean(axis=1))) < 0:
        F = F[:, ::-1].copy()
    return V, F


@lru_cache(maxsize=None)
def sphere_with_atlas():
    V, F = uv_sphere()
    UV, FUV = uv_atlas(V, F)
    return V, F, UV, FUV


def ict_with_atlas():
    """The ICT-FaceKit head shell in mm with an xatlas atlas cached under /tmp (None if absent)."""
    if not ICT_OBJ.is_file():
        return None
    cache = Path("/tmp/workbench_tex_ict_atlas_v2.npz")
    if cache.is_file():
        d = np.load(cache)
        return d["V"], d["F"], d["UV"], d["FUV"]
    from workbench.io.mesh import read_obj

    V, F, _, _ = read_obj(ICT_OBJ)
    F = F[np.all(F < ICT_SHELL, axis=1)]
    V = V[:ICT_SHELL] * 10.0  # cm -> mm
    UV, FUV = uv_atlas(V, F)
    np.savez(cache, V=V, F=F, UV=UV, FUV=FUV)
    return V, F, UV, FUV


def albedo(P: np.ndarray, scale: float = 60.0) -> np.ndarray:
    """A smooth procedural surface colour (N, 3) in [0, 255] of world points (N, 3) mm."""
    p = np.asarray(P, dtype=np.float64) / scale
    return 127.5 + 100.0 * np.column_stack([np.sin(p[:, 0] + 0.3 * p[:, 1]), np.cos(p[:, 1] - 0.5 * p[:, 2]), np.sin(p[:, 2] + p[:, 0] * 0.7)])


def photograph(V, F, camera: Camera, background=(0, 255, 0), supersample: int = 1, **material):
    """Unlit image (H, W, 3) uint8 of the mesh by the workbench renderer, and its mask; coloured by
    :func:`albedo` unless a material (``texture=, UV=, FUV=``) is given."""
    from workbench.render import render

    if not material:
        material = {"albedo_fn": lambda P: albedo(P) / 255.0}
    r = render(V, F, camera, ambient=1.0, supersample=supersample, background=background, **material)
    return r.rgb, r.mask


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)) ** 2)
    return float(10 * np.log10(255.0**2 / mse))

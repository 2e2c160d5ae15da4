"""Signed distance -> triangle mesh: narrow-band sampling, marching cubes, decimation, spheres.

Choices: the distance is sampled on a regular grid only in blocks near the surface (a coarse
pass decides which), polygonised by scikit-image's marching cubes (Lewiner), the largest
connected shell kept, then decimated by Open3D's quadric edge collapse to the requested
vertex count (feature-preserving, deterministic). Faces are wound counter-clockwise seen from
outside (outward normals).
"""

from __future__ import annotations

from typing import Callable

import igl
import numpy as np
import open3d as o3d
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from skimage.measure import marching_cubes

from workbench.core.mesh import face_cross

SDF = Callable[[np.ndarray], np.ndarray]


def sample_narrow_band(f: SDF, lo: np.ndarray, hi: np.ndarray, h: float, block: int = 8, chunk: int = 400_000) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``f`` on the grid ``lo + h * (i, j, k)`` covering the box [lo, hi].

    Blocks of ``block**3`` samples whose centre distance exceeds their half-diagonal + 3 mm
    are filled with that centre distance (sign right, magnitude irrelevant to marching cubes).

    Returns
    -------
    D : (nx, ny, nz) float32 samples, origin : (3,) position of sample (0, 0, 0), mm.
    """
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    nb = np.ceil((hi - lo) / (h * block)).astype(int)
    n = nb * block + 1
    D = np.empty(tuple(n), dtype=np.float32)
    bi = np.stack(np.meshgrid(*[np.arange(k) for k in nb], indexing="ij"), -1).reshape(-1, 3)
    centres = lo + (bi + 0.5) * block * h
    dc = np.concatenate([f(centres[i:i + chunk]) for i in range(0, len(centres), chunk)])
    active = np.abs(dc) < 0.5 * np.sqrt(3) * block * h + 3.0
    for (i, j, k), d in zip(bi[~active], dc[~active]):
        D[i * block:(i + 1) * block + 1, j * block:(j + 1) * block + 1, k * block:(k + 1) * block + 1] = d
    off = np.stack(np.meshgrid(*[np.arange(block + 1)] * 3, indexing="ij"), -1).reshape(-1, 3)
    act = bi[active]
    per = max(1, chunk // len(off))
    for s in range(0, len(act), per):
        idx = (act[s:s + per, None, :] * block + off[None]).reshape(-1, 3)
        D[idx[:, 0], idx[:, 1], idx[:, 2]] = f(lo + idx * h)
    return D, lo


def polygonise(f: SDF, lo, hi, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero level set of ``f`` as a closed triangle mesh (largest shell), outward normals.

    Returns
    -------
    V : (#V, 3) float64 mm, F : (#F, 3) int32.
    """
    D, origin = sample_narrow_band(f, lo, hi, h)
    V, F, _, _ = marching_cubes(D, level=0.0, spacing=(h, h, h), allow_degenerate=False, method="lewiner")
    V = V.astype(np.float64) + origin
    V, F = largest_component(V, F.astype(np.int64))
    if signed_volume(V, F) < 0:  # wind so that normals point outward
        F = F[:, ::-1]
    return V, np.ascontiguousarray(F, dtype=np.int32)


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed volume enclosed by a closed mesh (positive when faces wind outward), mm^3."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def components(F: np.ndarray, n: int) -> np.ndarray:
    """(n,) label of the connected component of every vertex (unreferenced vertices get their own)."""
    F = np.asarray(F, dtype=np.int64)
    r = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    c = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    A = sparse.coo_matrix((np.ones(len(r)), (r, c)), shape=(n, n))
    return connected_components(A, directed=False)[1]


def largest_component(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the component with the most faces; vertices renumbered in their original order."""
    lab = components(F, len(V))
    fl = lab[F[:, 0]]
    keep = np.bincount(fl).argmax()
    F = F[fl == keep]
    used = np.unique(F)
    remap = -np.ones(len(V), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return V[used], remap[F]


def decimate(V: np.ndarray, F: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadric edge-collapse decimation (Open3D) to about ``n_vertices`` vertices.

    Returns the decimated (V, F) with unreferenced vertices dropped.
    """
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(np.asarray(F, dtype=np.int32)))
    target = int(round(len(F) * n_vertices / max(len(V), 1)))
    m = m.simplify_quadric_decimation(target_number_of_triangles=target)
    m.remove_unreferenced_vertices()
    m.remove_degenerate_triangles()
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.triangles, dtype=np.int32)


CELL_FACES = 1500
"""Faces per cell of :func:`self_intersecting_faces`'s grid, on average."""


def self_intersecting_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(k,) sorted ids of faces that intersect a non-adjacent face (Open3D's exact test).

    Open3D tests every pair of faces; here its test runs on the cells of a grid over the mesh,
    each with the faces whose bounding boxes touch the cell (their vertex ids kept, so sharing a
    vertex still means adjacent). Two faces that intersect have overlapping boxes, hence a cell
    in common: the pairs found are Open3D's, at a fraction of its quadratic cost.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int32)
    if len(F) < 2:
        return np.zeros(0, dtype=np.int64)
    corners = V[F]
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    n = max(1, int(round((len(F) / CELL_FACES) ** (1 / 3))))
    v_lo, v_hi = lo.min(axis=0), hi.max(axis=0)
    size = np.maximum(v_hi - v_lo, 1e-12) / n
    c_lo = np.clip(((lo - v_lo) / size).astype(np.int64), 0, n - 1)
    c_hi = np.clip(((hi - v_lo) / size).astype(np.int64), 0, n - 1)
    cells, faces = [], []
    span = (c_hi - c_lo).max(axis=0)
    for dx in range(span[0] + 1):
        for dy in range(span[1] + 1):
            for dz in range(span[2] + 1):
                c = c_lo + (dx, dy, dz)
                ok = np.all(c <= c_hi, axis=1)
                cells.append((c[ok] @ (n * n, n, 1)))
                faces.append(np.flatnonzero(ok))
    cells, faces = np.concatenate(cells), np.concatenate(faces)
    order = np.lexsort((faces, cells))
    cells, faces = cells[order], faces[order]
    bounds = np.flatnonzero(np.diff(cells)) + 1
    vertices = o3d.utility.Vector3dVector(V)
    found = []
    for group in np.split(faces, bounds):
        if len(group) < 2:
            continue
        m = o3d.geometry.TriangleMesh(vertices, o3d.utility.Vector3iVector(F[group]))
        pairs = np.asarray(m.get_self_intersecting_triangles()).reshape(-1)
        found.append(group[pairs])
    return np.unique(np.concatenate(found)) if found else np.zeros(0, dtype=np.int64)


def relax_self_intersections(V: np.ndarray, F: np.ndarray, rounds: int = 6, keep=()) -> np.ndarray:
    """Remove self-intersections by Laplacian smoothing around them (2-ring, a few passes).

    Vertices listed in ``keep`` stay where they are.

    Returns the new (#V, 3) positions; raises RuntimeError if intersections remain.
    """
    V = np.array(V, dtype=np.float64, copy=True)
    adj = igl.adjacency_list(np.asarray(F, dtype=np.int64))
    for _ in range(rounds):
        bad = self_intersecting_faces(V, F)
        if len(bad) == 0:
            return V
        verts = set(np.unique(F[bad]).tolist())
        for _ring in range(2):
            verts |= {j for i in list(verts) for j in adj[i]}
        verts -= set(int(k) for k in keep)
        for _pass in range(3):
            for i in sorted(verts):
                V[i] = 0.5 * V[i] + 0.5 * V[adj[i]].mean(axis=0)
    if len(self_intersecting_faces(V, F)):
        raise RuntimeError("could not remove the self-intersections of the mesh")
    return V


def uv_sphere(center: np.ndarray, radius: float, axis: np.ndarray, n_lat: int = 20, n_lon: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Closed latitude-longitude sphere whose pole points along ``axis`` (outward normals).

    Returns V : ((n_lat - 1) * n_lon + 2, 3), F : (2 * n_lon * (n_lat - 1), 3) int32.
    """
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    t = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(t, a)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    th = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    T, Ph = np.meshgrid(th, ph, indexing="ij")
    dirs = (np.cos(T)[..., None] * a + np.sin(T)[..., None] * (np.cos(Ph)[..., None] * u + np.sin(Ph)[..., None] * v)).reshape(-1, 3)
    V = np.vstack([a, dirs, -a]) * radius + center
    F = []
    ring = lambda i, j: 1 + i * n_lon + (j % n_lon)  # noqa: E731
    for j in range(n_lon):
        F.append([0, ring(0, j), ring(0, j + 1)])
    for i in range(n_lat - 2):
        for j in range(n_lon):
            F.append([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)])
            F.append([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)])
    last = len(V) - 1
    for j in range(n_lon):
        F.append([last, ring(n_lat - 2, j + 1), ring(n_lat - 2, j)])
    F = np.array(F, dtype=np.int32)
    # orient outward: the first face's normal must point away from the centre
    n = face_cross(V, F)
    if np.sum(n * (V[F].mean(1) - center)) < 0:
        F = F[:, ::-1].copy()
    return V, F

"""The detector's own landmark convention on a mesh: which vertex the detector calls "landmark n".

A detector's point n and a model's landmark vertex n are both "iBUG-68 point n", but drawn by
different hands: the 300-W annotators put the lip corners, nose bridge and brow points a few mm
away from where a modeller picks the vertex (measured on the ICT-FaceKit heads: ~2/3 of the
3D error of detected landmarks is a per-landmark offset common to every head; see
benchmarks/bench_detect.py). When the fit warps a generic model onto *detected* landmarks, the
model's landmark vertices should follow the detector's convention, not the modeller's.

:func:`convention_vertices` derives them, as the issue suggests, by nearest points on a reference
face: render the reference (generic) head from several views, detect, keep what the views agree
on (:mod:`workbench.landmarks.consistency`), triangulate, and snap every point to the closest
vertex of the surface (Open3D closest point, then the nearest corner of that triangle). Jaw
contour points (0-16) follow the silhouette, so their snapped vertex is only right for views like
the ones used; the distance to the surface is returned so a caller can see it.
"""

from __future__ import annotations

import numpy as np

from workbench.landmarks.autodetect import detect_views
from workbench.render.scene import RayScene
from workbench.rig.camera import Camera


def convention_vertices(
    V: np.ndarray, F: np.ndarray, cameras: list[Camera], images: list[np.ndarray], backend: str = "dlib"
) -> tuple[dict[str, int], dict[str, float]]:
    """Vertex of the mesh that the detector's landmark n lands on, for every name the views agree on.

    Parameters
    ----------
    V : (#V, 3) mm, F : (#F, 3): the reference head, in the world frame of ``cameras``.
    cameras : V calibrated cameras; images : their (H, W, 3) uint8 renders of the head.
    backend : detector backend.

    Returns
    -------
    vertices : name -> vertex index.
    off_surface_mm : name -> distance of the triangulated point to the surface, mm.
    """
    dv = detect_views(images, cameras, backend)
    ok = np.flatnonzero(dv.check.valid)
    if ok.size == 0:
        return {}, {}
    X = dv.check.X[ok]
    q, prim, dist = RayScene(V, F).closest(X)
    tri = np.asarray(F, dtype=np.int64)[prim]  # (n, 3)
    corner = np.argmin(np.linalg.norm(np.asarray(V)[tri] - q[:, None, :], axis=2), axis=1)
    verts = tri[np.arange(len(ok)), corner]
    names = [dv.names[j] for j in ok]
    return {n: int(v) for n, v in zip(names, verts)}, {n: float(d) for n, d in zip(names, dist)}

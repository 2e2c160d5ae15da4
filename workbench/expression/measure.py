"""What an expression did to the eyes and the lips: lid gap and lip protrusion, in mm.

Choices the paper leaves open (it reports no such figures)
-----------------------------------------------------------
Lid gap. How much eyeball shows between the lids, seen from the front: rays along -z on a
    ``step_mm`` grid over each eye's landmark box (iBUG 36-41 right, 42-47 left, widened by
    ``margin_mm``); a ray whose first hit is an eyeball triangle (all corners in the model's
    ``eyeballs`` region) sees the eye. Per grid column the gap is the number of such rays times
    the step; the figure is the largest over the columns of both eyes (0 when the lids meet
    everywhere). On a neutral head it is the open eye's height.
Lip protrusion. The mean +z (forward, out of the face) displacement of the outer-lip midline
    landmarks iBUG 51 (upper) and 57 (lower), mm.
"""

from __future__ import annotations

import numpy as np

from workbench.core.figures import round_figure
from workbench.core.rayscene import RayScene

EYES = {"r": [str(i) for i in range(36, 42)], "l": [str(i) for i in range(42, 48)]}
LIP_MIDLINE = ("51", "57")


def lid_gaps(X: np.ndarray, F: np.ndarray, eyeball_vertices: np.ndarray, landmarks: dict[str, int],
             V_ref: np.ndarray | None = None, step_mm: float = 0.1, margin_mm: float = 2.0) -> dict[str, float]:
    """Largest visible eyeball height (mm) of each eye between its lids, seen from the front (+z).

    Parameters
    ----------
    X : (#V, 3) posed positions, mm; F : (#F, 3) triangles.
    eyeball_vertices : indices of the eyeball vertices (the ``eyeballs`` region).
    landmarks : iBUG name -> vertex index (needs 36-47).
    V_ref : (#V, 3) positions whose landmarks frame the grid (default X: the posed eye corners).
    step_mm : grid spacing; margin_mm : widening of each eye's landmark box.

    Returns
    -------
    {"l": mm, "r": mm}; an eye whose landmarks are missing is left out.
    """
    X = np.asarray(X, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    ref = X if V_ref is None else np.asarray(V_ref, dtype=np.float64)
    eye = np.zeros(len(X), bool)
    eye[np.asarray(eyeball_vertices, dtype=np.int64)] = True
    eye_face = eye[F].all(axis=1)
    scene = RayScene(X, F)
    out = {}
    for side, names in EYES.items():
        if not all(n in landmarks for n in names):
            continue
        P = ref[[landmarks[n] for n in names]]
        lo, hi = P.min(axis=0) - margin_mm, P.max(axis=0) + margin_mm
        xs = np.arange(lo[0], hi[0] + step_mm / 2, step_mm)
        ys = np.arange(lo[1], hi[1] + step_mm / 2, step_mm)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        z0 = X[:, 2].max() + 10.0
        O = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z0)], axis=1)
        hits = scene.cast(O, np.tile([0.0, 0.0, -1.0], (len(O), 1)))
        sees = np.zeros(len(O), bool)
        ok = hits.prim >= 0
        sees[ok] = eye_face[hits.prim[ok]]
        out[side] = round_figure(sees.reshape(gx.shape).sum(axis=1).max() * step_mm, 6)
    return out


def lip_protrusion(V: np.ndarray, X: np.ndarray, landmarks: dict[str, int]) -> float:
    """Mean forward (+z) displacement (mm) of the lip midline landmarks iBUG 51 and 57 from V to X."""
    idx = [landmarks[n] for n in LIP_MIDLINE if n in landmarks]
    if not idx:
        return 0.0
    return round_figure(np.mean(np.asarray(X)[idx, 2] - np.asarray(V)[idx, 2]), 6)



def mirror_samples(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each vertex's mirror image across x = 0 lies on the mesh (the generic head, whose
    surface, not its triangulation, is symmetric): ``tri (#V,)`` triangle ids, ``bary (#V, 3)``
    barycentric coordinates and ``dist (#V,)`` mm from the mirrored point to the surface. A field
    on any head of the same topology is sampled there with :func:`sample_at`."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    q, tri, dist = RayScene(V, F).closest(V * np.array([-1.0, 1.0, 1.0]))
    A, B, C = (V[F[tri, k]] for k in range(3))
    v0, v1, v2 = B - A, C - A, q - A
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = np.where(np.abs(d00 * d11 - d01 ** 2) > 1e-18, d00 * d11 - d01 ** 2, 1.0)
    b1, b2 = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    return tri, np.column_stack([1.0 - b1 - b2, b1, b2]), dist


def sample_at(field: np.ndarray, F: np.ndarray, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(m, k) a per-vertex ``field (#V, k)`` interpolated at barycentric points ``(tri, bary)``."""
    Fi = np.asarray(F, dtype=np.int64)[tri]
    return np.einsum("mj,mjk->mk", bary, np.asarray(field)[Fi])


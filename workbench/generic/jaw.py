"""Jaw rotation: the jaw-weighted skin turned about the axis through the jaw joints (paper Sec. 3.2; docs/method.md#jaw-rotation).

Choices the paper leaves open
-----------------------------
Blending by the weights.
    Each vertex is rotated by ``w * angle`` about the axis (Rodrigues), not moved to the blend
    ``(1 - w) P + w R(angle) P`` of its rest and fully rotated positions. Both agree at w = 0 and
    w = 1; in between the rotation keeps every vertex at its distance from the axis, on the arc,
    while the linear blend cuts the chord and pulls the partly-weighted skin of the cheeks and
    lip corners in towards the axis (by up to ``r (1 - cos(angle/2))``, 0.8 mm at 20 degrees and
    r = 50 mm), a crease along the weight gradient.
Direction.
    The axis runs between the two joint points, oriented towards +x (the subject's left, the
    head frame of the contract), so a positive angle (right-hand rule) swings the chin down and
    back: it opens the mouth.
"""

from __future__ import annotations

import numpy as np

from workbench.core.mesh import face_cross, flipped


def jaw_axis_direction(jaw_axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origin (3,) and unit direction (3,) of the jaw axis, the direction oriented towards +x.

    Parameters
    ----------
    jaw_axis : (2, 3) the two temporomandibular joint points, mm.
    """
    a = np.asarray(jaw_axis, dtype=np.float64).reshape(2, 3)
    k = a[1] - a[0]
    n = np.linalg.norm(k)
    if n == 0:
        raise ValueError("jaw axis points coincide")
    k = k / n
    if k[0] < 0:
        k = -k
    return a[0], k


def rotate_about_axis(P: np.ndarray, origin: np.ndarray, k: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotate points about the line (origin, unit k) by per-point angles (Rodrigues' formula).

    Parameters
    ----------
    P : (N, 3) points; origin, k : (3,) a point on the axis and its unit direction;
    angles : (N,) or scalar, radians, right-handed about k.

    Returns
    -------
    (N, 3) rotated points: ``o + p cos + (k x p) sin + k (k . p)(1 - cos)`` with ``p = P - o``.
    """
    p = np.asarray(P, dtype=np.float64) - origin
    th = np.broadcast_to(np.asarray(angles, dtype=np.float64), (len(p),))
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    kp = p @ k
    return origin + p * c + np.cross(k, p) * s + np.outer(kp, k) * (1.0 - c)


def jaw_displacement(V: np.ndarray, weights: np.ndarray, jaw_axis: np.ndarray, angle_deg: float) -> np.ndarray:
    """Displacement (#V, 3) mm of opening the jaw by ``angle_deg``: each vertex turned by w * angle.

    Parameters
    ----------
    V : (#V, 3) neutral positions, mm.
    weights : (#V,) jaw weights in [0, 1] (0 = skull, 1 = rigidly with the mandible).
    jaw_axis : (2, 3) joint points, mm.
    angle_deg : opening angle in degrees (> 0 opens the mouth).
    """
    V = np.asarray(V, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    dV = np.zeros_like(V)
    moving = np.flatnonzero(w > 0)
    if angle_deg == 0 or moving.size == 0:
        return dV
    o, k = jaw_axis_direction(jaw_axis)
    dV[moving] = rotate_about_axis(V[moving], o, k, w[moving] * np.deg2rad(angle_deg)) - V[moving]
    return dV


CHECK_DEG = (5.0, 10.0, 15.0, 20.0)
"""Opening angles (deg) at which the jaw's own folds are counted and repaired: the presets' and
ARKit's jaw angles lie within them (jaw_open 20, jawOpen 18)."""


def jaw_fold_counts(V: np.ndarray, F: np.ndarray, weights: np.ndarray, jaw_axis: np.ndarray,
                    angles_deg=CHECK_DEG) -> dict[str, int]:
    """Triangles the jaw rotation alone turns over at each opening angle: a check of the jaw weights.

    The weighted rotation folds the skin where the weight drops from 1 to 0 over less than about
    ``r * angle`` along the motion (r the distance from the axis), typically under the chin, and a
    sliver triangle that spans the lips' parting line folds at any angle.

    Returns
    -------
    {"<angle>": count} with the angle formatted ``%g``.
    """
    F = np.asarray(F, dtype=np.int64)
    V = np.asarray(V, dtype=np.float64)
    act = (np.asarray(weights) > 0)[F].any(axis=1)
    Fa = F[act]
    n0 = face_cross(V, Fa)
    out = {}
    for a in angles_deg:
        X = V + jaw_displacement(V, weights, jaw_axis, a)
        out[f"{a:g}"] = int(np.count_nonzero(flipped(n0, X, Fa)))
    return out

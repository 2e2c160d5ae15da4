"""Landmarks defined on the parametric head: anatomical anchor points projected onto its surface.

Every landmark (iBUG-68 + ear points) has an anchor computed from the feature points of
:class:`~workbench.generic.shape.Anatomy` (eye centre and fissure, mouth line and width, nose,
jaw, ears), so the same definition holds for every identity. The anchor is moved onto the
zero level set of the skin distance by Newton steps along the distance gradient (the closest
surface point), which puts e.g. the inner-lip points on the correct lip rim because their
anchors sit on that side of the mouth slit.

Choice: anchor offsets are proportions measured on an adult head (iBUG placement conventions:
jaw line 0-16 along the mandible outline, lid points at about 1/4 and 3/4 of the fissure,
nostril points on the nostril base, inner lip points on the lip rims at the slit).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from workbench.generic import shape
from workbench.generic.sdf import rot
from workbench.generic.shape import Anatomy, skin_sdf
from workbench.landmarks.scheme import NAMES

# Jaw line (subject's right, iBUG 0..8): (|x|, y, z) mm on the generic head; x scales with the
# head width at the top and the jaw width at the chin, y with the chin height (see anchors()).
_JAW = np.array([
    [73.6, 1.8, 26.6], [72.8, -20.1, 29.3], [69.4, -39.6, 35.3], [65.6, -58.6, 41.7], [57.2, -79.9, 51.3],
    [43.0, -97.1, 63.5], [30.5, -104.1, 77.7], [15.4, -107.6, 92.7], [0.0, -110.7, 94.3],
])
# Brows (right side 17..21): (x offset from the eye centre outward, y above the eye centre, z)
_BROW = np.array([[26.7, 17.5, 69.1], [17.8, 25.3, 79.9], [6.4, 28.1, 88.3], [-7.4, 27.4, 94.8], [-19.8, 24.6, 97.3]])
# Right eye 36..41 in the fissure frame (x outward, y up), as fractions of (half width, half height)
_EYE = np.array([[1.0, 0.0], [0.55, 0.95], [-0.28, 0.95], [-1.0, 0.0], [-0.32, -0.95], [0.54, -0.95]])
# Outer lip 48..59 and inner lip 60..67 (right-to-left as iBUG orders them), relative to the
# mouth: (x / half width, y above the mouth line / lip thickness, mm behind the mouth front)
_LIPS = np.array([
    [-1.0, -0.25, 10.6], [-0.67, 0.9, 0.3], [-0.29, 1.45, -4.8], [0.0, 1.35, -5.9], [0.29, 1.45, -4.8], [0.67, 0.9, 0.3],
    [1.0, -0.25, 10.6], [0.71, -1.08, 3.5], [0.41, -1.45, -1.4], [0.0, -1.56, -3.0], [-0.41, -1.45, -1.4], [-0.71, -1.08, 3.5],
    [-0.87, 0.12, 11.2], [-0.40, 0.22, 1.6], [0.0, 0.22, -0.3], [0.40, 0.22, 1.6],
    [0.87, 0.12, 11.2], [0.42, -0.22, 2.1], [0.0, -0.22, 0.0], [-0.42, -0.22, 2.1],
])


def anchors(a: Anatomy) -> dict[str, np.ndarray]:
    """Anchor point (3,) of every landmark name, mm, before projection onto the surface."""
    p = a.p
    out: dict[str, np.ndarray] = {}
    # jaw line: upper points follow the head width, lower ones the jaw and chin
    for i, (x, y, z) in enumerate(_JAW):
        t = i / 8.0
        sx = (1 - t) * p.head_width + t * p.jaw_width
        y_new = y if i <= 1 else a.mouth_y + (y + 68.6) * (1.0 + (p.chin_height * p.face_height - 1.0) * min(1.0, (i - 1) / 5.0))
        if i >= 6:
            y_new = a.chin[1] + (y + 110.7) * p.chin_height
        q = np.array([-x * sx, y_new, z + (a.chin[2] - 93.0) * t])
        out[str(i)] = q
        out[str(16 - i)] = q * [-1, 1, 1]
    # brows
    for i, (dx, dy, z) in enumerate(_BROW):
        q = np.array([-(a.eye_c[0] + dx), a.eye_c[1] + dy * (0.7 + 0.3 * p.brow_ridge), z])
        out[str(17 + i)] = q
        out[str(26 - i)] = q * [-1, 1, 1]
    # nose bridge and tip on the midline, nostril base
    for k, t in enumerate((0.0, 1 / 3, 2 / 3, 1.0)):
        q = (1 - t) * a.nasion + t * a.nose_tip
        out[str(27 + k)] = np.array([0.0, q[1], q[2] + 4.0])
    sub = a.subnasale
    out["33"] = sub + [0.0, 0.0, 3.0]
    out["32"] = sub + [-6.0 * p.nose_width, 0.6, 0.0]
    out["31"] = sub + [-12.5 * p.nose_width, 0.6, -6.0]
    out["34"], out["35"] = out["32"] * [-1, 1, 1], out["31"] * [-1, 1, 1]
    # eyes: lid margins around the fissure (right eye 36..41, left 42..47 mirrored)
    R = rot(*shape.FISSURE_TURN)  # read at call time: benchmarks/tune_generic_eyes.py varies them
    half_w, half_h = shape.FISSURE_HALF
    for i, (u, v) in enumerate(_EYE):
        local = np.array([u * half_w, v * half_h, a.eye_r + 2.0])
        q = a.eye_c + R @ local
        q_r = q * [-1, 1, 1]
        out[str(36 + i)] = q_r
    # left eye: 42..47 mirror 39, 38, 37, 36, 41, 40
    for l, r in zip(range(42, 48), (39, 38, 37, 36, 41, 40)):
        out[str(l)] = out[str(r)] * [-1, 1, 1]
    # lips
    for i, (u, v, dz) in enumerate(_LIPS):
        out[str(48 + i)] = np.array([u * a.mouth_half, a.mouth_y + v * a.lip_th, a.mouth_z - dz])
    # inner lips must stay on their own side of the slit
    for n in ("61", "62", "63"):
        out[n][1] = max(out[n][1], a.mouth_y + 1.6)
    for n in ("65", "66", "67"):
        out[n][1] = min(out[n][1], a.mouth_y - 1.6)
    # ears (subject's right ear has x < 0)
    ec, s = a.ear_c, a.ear_s
    Re = rot(yaw_deg=-25.0, pitch_deg=-8.0)
    ears = {
        "tragus": np.array([ec[0] - 4.0, ec[1] - 3.0, ec[2] + 17.0]),
        "helix_top": ec + Re @ np.array([6.0, 31.0 * s, -2.0]),
        "lobule": ec + Re @ np.array([6.0, -29.0 * s, 2.0]),
    }
    for part, q in ears.items():
        out[f"ear_l_{part}"] = q
        out[f"ear_r_{part}"] = q * [-1, 1, 1]
    return {n: np.asarray(out[n], dtype=np.float64) for n in NAMES}


def project_to_surface(f: Callable[[np.ndarray], np.ndarray], Q: np.ndarray, iters: int = 30, eps: float = 0.05) -> np.ndarray:
    """Move points ``Q`` (N, 3) onto the zero level set of ``f`` by Newton steps along its gradient.

    Steps are clamped to 3 mm so points do not jump across thin parts (lips, lids).
    """
    Q = np.array(Q, dtype=np.float64, copy=True)
    E = np.eye(3) * eps
    for _ in range(iters):
        d = f(Q)
        G = np.stack([(f(Q + E[k]) - f(Q - E[k])) / (2 * eps) for k in range(3)], axis=1)
        g2 = np.maximum((G * G).sum(1), 1e-6)
        step = (d / g2)[:, None] * G
        n = np.linalg.norm(step, axis=1, keepdims=True)
        Q -= step * np.minimum(1.0, 3.0 / np.maximum(n, 1e-12))
        if np.abs(d).max() < 1e-4:
            break
    return Q


def surface_landmarks(a: Anatomy, design=None) -> dict[str, np.ndarray]:
    """Landmark name -> (3,) point on the skin surface of the head with anatomy ``a`` (mm)."""
    A = anchors(a)
    names = list(A)
    Q = project_to_surface(lambda P: skin_sdf(P, a, design), np.stack([A[n] for n in names]))
    return dict(zip(names, Q))

"""Test heads for the expression tests: the ICT-FaceKit generic face with hand-placed muscles.

The ICT head (../shared/assets/ict_facekit, cm, see its SOURCE.md) is cut to its face and
head&neck vertices (0-11247; the mouth is open at the lips), scaled to mm, and given a jaw
(axis through the jaw joints, weights from the kit's own jawOpen shape: the fraction of a rigid
turn each vertex makes there; ``hard=True`` rounds them to 0/1, the paper's "only the lower lip
rotates" case) and a few Waters muscles placed by hand from its landmarks.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from tests.support.paths import asset
from workbench.io.mesh import read_obj
from workbench.generic.model import LinearMuscle, Sphincter
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

ICT_LANDMARKS = list(ICT_FACEKIT_IBUG68)
N_KEEP = 11248  # face 0-9408 + head&neck 9409-11247
JAW_AXIS = np.array([[-65.0, 20.0, 15.0], [65.0, 20.0, 15.0]])


# the card's own muscle types, under the short names these tests use
Linear, Ring = LinearMuscle, Sphincter


def linear(name, v1, v2, zone=40.0):
    v1, v2 = np.asarray(v1, float), np.asarray(v2, float)
    L = np.linalg.norm(v2 - v1)
    return Linear(name, v1, v2, zone, 0.85 * L, 1.3 * L)


_CACHE = {}


def ict_head(hard: bool = True) -> SimpleNamespace:
    if hard in _CACHE:
        return _CACHE[hard]
    V, F, UV, FUV = read_obj(asset("ict_facekit", "generic_neutral_mesh.obj"))
    J, _, _, _ = read_obj(asset("ict_facekit", "jawOpen.obj"))
    keep = (F < N_KEEP).all(axis=1)
    F, FUV = F[keep], FUV[keep]
    V, J = V[:N_KEEP] * 10.0, J[:N_KEEP] * 10.0
    o, k = JAW_AXIS[0], np.array([1.0, 0, 0])
    p = V - o
    r = np.linalg.norm(p - np.outer(p @ k, k), axis=1)
    w = np.clip(np.linalg.norm(J - V, axis=1) / (np.deg2rad(15.3) * np.maximum(r, 1e-9)), 0.0, 1.0)
    if hard:
        w = (w > 0.5).astype(float)
    lm = {str(i): int(v) for i, v in enumerate(ICT_LANDMARKS)}
    P = {k_: V[v] for k_, v in lm.items()}
    muscles = []
    for side, s in (("l", 1.0), ("r", -1.0)):
        corner = P["54"] if s > 0 else P["48"]
        muscles.append(linear(f"zygomatic_major_{side}", [s * 55.0, 5.0, 75.0], corner))
        brow_in, brow_out = (P["22"], P["26"]) if s > 0 else (P["21"], P["17"])
        muscles.append(linear(f"frontalis_inner_{side}", brow_in + [0, 45.0, -25.0], brow_in + [0, 5.0, 0]))
        muscles.append(linear(f"frontalis_outer_{side}", brow_out + [0, 45.0, -25.0], brow_out + [0, 5.0, 0]))
        muscles.append(linear(f"depressor_anguli_oris_{side}", corner + [s * 8.0, -30.0, -8.0], corner))
    mouth = 0.5 * (P["62"] + P["66"])
    muscles.append(Ring("orbicularis_oris", mouth + [0, 0, -4.0], np.eye(3), (30.0, 18.0)))
    regions = {"skull": np.arange(9409, N_KEEP), "eyeballs": np.zeros(0, int), "mouth_cavity": np.zeros(0, int),
               "face": np.arange(9409)}
    head = SimpleNamespace(V=V, F=F, UV=UV, FUV=FUV, landmarks=lm, jaw_weights=w, jaw_axis=JAW_AXIS,
                           regions=regions, muscles=muscles)
    _CACHE[hard] = head
    return head

"""How the generic head's eye region was tuned: robust least squares against reference heads.

Tunes, in this process only, the eyelid dome (:data:`workbench.generic.shape.LID_DOME`), the
eye opening's turn and half size (``FISSURE_TURN``, ``FISSURE_HALF``) and the masses
``orbit, cheek, brow, cheek_low, face_mid`` of ``DESIGN``, and prints the values to write into
``workbench/generic/shape.py``. Objective, per reference head: the generic head fitted by
similarity + RBF from its 68 landmarks (the anthropometric check,
:func:`workbench.generic.anthropometry.landmark_map`), point-to-plane distance of its inner-face
points to the reference surface, soft-L1 at 0.05 mm; plus the eye proportions held at adult
values (Farkas 1994: en-en 34 +- 1.5 mm, ex-ex 89 +- 2 mm, canthal tilt +4 +- 1.5 deg), and
each parameter kept near its start (weight 0.3 per scale: 3 mm, 5 deg, 2 mm blend; lid and
opening 0.4-3). The surface is sampled cheaply: the shipped card's inner-face vertices moved
onto the new zero level set (:func:`workbench.generic.features.project_to_surface`).

Reference heads: ICT-FaceKit's neutral head and identities 3 and 4 (third party,
read from ``../shared/assets``, nothing of them stored). Identities 1 and 2 are held out: the
anthropometric check and ``bench_detect_chain.py`` measure the tuned card on them.
(The rest of ``DESIGN`` was tuned once before, on all five heads.)

    python -m benchmarks.tune_generic_eyes [--evals 20]      (~10 min)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from workbench.core.rayscene import RayScene
from workbench.generic import features, shape
from workbench.generic.anthropometry import eye_proportions, landmark_map
from workbench.generic.model import default_card_path, load_model
from workbench.generic.skin import inner_face
from workbench.landmarks.scheme import IBUG68

from benchmarks.bench_generic_anthropometry import ICT, ICT_68, ict_head  # the same heads, found and loaded the same way

REFERENCE = ("generic_neutral_mesh.obj", "identities/ict_identity_seed3.obj", "identities/ict_identity_seed4.obj")
MASSES = ("orbit", "cheek", "brow", "cheek_low", "face_mid")
FARKAS = {"intercanthal_mm": (34.0, 1.5), "biocular_mm": (89.0, 2.0), "canthal_tilt_deg": (4.0, 1.5)}
EYE_SCALE = np.array([1.0, 1.5, 2.0, 2.0, 2.0, 3.0, 1.0, 0.5, 0.4])
"""Scales of the eye parameters: lid thickness, blend, medial and forward shift (mm); yaw, pitch,
roll of the opening (deg); its half width and half height (mm)."""
MASS_SCALE = np.array([3, 3, 3, 3, 3, 3, 5, 5, 5, 2.0])
PRIOR = 0.3


def eye_params() -> np.ndarray:
    """(9,) the current eye constants of :mod:`workbench.generic.shape` (see ``EYE_SCALE``)."""
    return np.array([*shape.LID_DOME, *shape.FISSURE_TURN, *shape.FISSURE_HALF], dtype=np.float64)


def apply(x: np.ndarray) -> dict:
    """Set the eye constants from ``x`` (in this process) and return DESIGN with the tuned masses."""
    e = x[:9]
    shape.LID_DOME = (max(e[0], shape.EYE_GAP + 0.2), max(e[1], 0.5), e[2], e[3])
    shape.FISSURE_TURN = (e[4], e[5], e[6])
    shape.FISSURE_HALF = (e[7], e[8])
    design = dict(shape.DESIGN)
    for k, name in enumerate(MASSES):
        op, _, anchor, spec = shape.DESIGN[name]
        v = [float(u) for u in x[9 + 10 * k: 19 + 10 * k]]
        if spec[0] == 0.0:  # a midline mass stays centred and unturned
            v[0] = v[6] = v[8] = 0.0
        design[name] = (op, max(v[9], 0.5), anchor, tuple(v[:9]))
    return design


def reference_heads(names=REFERENCE) -> list[tuple[str, RayScene, np.ndarray, np.ndarray]]:
    """(name, skin scene, triangle normals, 68 landmarks) of each reference head, mm."""
    out = []
    for rel in names:
        V, F = ict_head(ICT / rel)
        N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        out.append((Path(rel).stem, RayScene(V, F), N / np.linalg.norm(N, axis=1, keepdims=True), V[ICT_68]))
    return out


def objective(P0: np.ndarray, heads, x0: np.ndarray, scale: np.ndarray):
    """Residual function of the parameter vector (see the module docstring); ``P0`` (N, 3) surface seeds."""
    a = shape.anatomy(shape.HeadParams())
    names = list(IBUG68)

    def fun(x, report=False):
        design = apply(x)
        P = features.project_to_surface(lambda X: shape.skin_sdf(X, a, design), P0, iters=8)
        lm = features.surface_landmarks(a, design)
        L = np.stack([lm[n] for n in names])
        r = []
        for name, scene, N, T in heads:
            Q = landmark_map(L, T)(P)
            q, prim, _ = scene.closest(Q)
            r.append(np.einsum("ij,ij->i", Q - q, N[prim]))
            if report:
                print(f"  {name:24s} inner face median {np.median(np.abs(r[-1])):.3f} p95 {np.percentile(np.abs(r[-1]), 95):.3f} mm")
        e = eye_proportions(L)
        if report:
            print("  eyes", {k: round(v, 2) for k, v in e.items()})
        farkas = [(e[k] - m) / s for k, (m, s) in FARKAS.items()]
        return np.concatenate([np.concatenate(r) / np.sqrt(len(P)), farkas, PRIOR * (x - x0) / scale / np.sqrt(len(x))])

    return fun


def jacobian(fun, scale: np.ndarray):
    """Forward differences with steps of 0.1 x each parameter's scale (the surface is sampled, so tiny steps only see noise)."""
    def jac(x):
        f0 = fun(x)
        J = np.empty((len(f0), len(x)))
        for k in range(len(x)):
            h = 0.1 * scale[k]
            xk = x.copy()
            xk[k] += h
            J[:, k] = (fun(xk) - f0) / h
        return J
    return jac


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--evals", type=int, default=20)
    args = ap.parse_args()
    if not (ICT / REFERENCE[0]).is_file():
        print(f"tune_generic_eyes: {ICT / REFERENCE[0]} is absent (set WORKBENCH_ASSETS)", file=sys.stderr)
        return 2
    model = load_model(default_card_path())
    P0 = model.V[inner_face(model)]
    x0 = np.concatenate([eye_params()] + [[*shape.DESIGN[n][3], shape.DESIGN[n][1]] for n in MASSES])
    scale = np.concatenate([EYE_SCALE] + [MASS_SCALE] * len(MASSES))
    fun = objective(P0, reference_heads(), x0, scale)
    print("start")
    fun(x0, report=True)
    res = least_squares(fun, x0, jac=jacobian(fun, scale), x_scale=scale, loss="soft_l1", f_scale=0.05, max_nfev=args.evals)
    print("tuned")
    fun(res.x, report=True)
    design = apply(res.x)
    e = res.x
    print(f"LID_DOME = ({', '.join(f'{v:.2f}' for v in shape.LID_DOME)})")
    print(f"FISSURE_TURN = ({e[4]:.2f}, {e[5]:.2f}, {e[6]:.2f})")
    print(f"FISSURE_HALF = ({e[7]:.2f}, {e[8]:.2f})")
    for n in MASSES:
        op, k, anchor, spec = design[n]
        print(f'    "{n}": ("{op}", {k:.2f}, "{anchor}", ({", ".join(f"{u:.2f}" for u in spec)})),')
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: one expression frame (every muscle + the jaw) on the shipped ~24k-vertex head, and the relaxation.

Ours: :meth:`workbench.expression.pose.ExpressionRig.driven`: the muscles as one sparse product
with the per-head basis of unit-K displacements (Waters' fields are linear in K), plus the
vectorised Rodrigues jaw rotation. Peer, in the same run
on the same head: a straightforward reference that loops over muscles and vertices in Python,
Eq. (7)-(11), the sheet muscles, the sphincter bulge and the jaw's and lids' Rodrigues rotations
written out per vertex; the two must agree.
Frame times are the best of ``REPEATS`` runs. The fold guard (``guard.py``) is timed apart: it
costs one triangle-orientation check when nothing folds, and a few rounds of checks where it must
scale a field down (all 21 muscles, the lids included, at half strength do fold; so does the smile preset's
zygomatic pull at the mouth corners). The mass-spring relaxation of a 20-degree jaw
opening is timed separately with its step count (first run; the relaxation is deterministic):
it relaxes around the mouth corners only and checks every step for folds (``springs.py``).
"""

from __future__ import annotations

import math
import time

import numpy as np
from benchmarks.timing import best_of

from workbench.expression.muscles import expression_displacement
from workbench.expression.pose import ExpressionRig
from workbench.expression.presets import Expression, activations_for, contractions, load_presets

REPEATS = 15


def _all_muscles(model, jaw_deg: float = 10.0) -> Expression:
    return Expression("all", {m.name: 0.5 for m in model.muscles}, jaw_deg)


def reference_frame(model, K: dict[str, float], jaw_deg: float, form: str, movable: np.ndarray,
                    bulge: dict[str, float], lids=(), closure: dict[str, float] | None = None,
                    share: np.ndarray | None = None) -> np.ndarray:
    """Per-vertex Python loops: the peer implementation (same conventions as workbench.expression).

    ``lids``: the rig's lid data (per eye the turning vertices and their full-closure angles,
    like the jaw weights an input), turned per vertex by ``closure[side]`` with Rodrigues."""
    V = model.V.tolist()
    out = [list(p) for p in V]
    for m in model.muscles:
        k = K.get(m.name, 0.0)
        if k == 0.0:
            continue
        if hasattr(m, "semi_axes_mm"):
            C = m.center.tolist()
            eM, em, en = (a.tolist() for a in m.axes)
            lM, lm = m.semi_axes_mm
            depth = min(lM, lm)
            for i, P in enumerate(V):
                if not movable[i]:
                    continue
                d = [P[0] - C[0], P[1] - C[1], P[2] - C[2]]
                pM = sum(a * b for a, b in zip(d, eM))
                pm = sum(a * b for a, b in zip(d, em))
                pn = sum(a * b for a, b in zip(d, en))
                f = 1.0 - math.sqrt(lM * lM * pm * pm + lm * lm * pM * pM) / (lM * lm)
                if f <= 0 or abs(pn) >= depth:
                    continue
                w = -k * f * math.cos(math.pi / 2 * abs(pn) / depth)
                r = math.hypot(pM, pm)
                for c in range(3):
                    out[i][c] += w * (pM * eM[c] + pm * em[c]) - bulge.get(m.name, 0.0) * w * r * en[c]
        elif hasattr(m, "width_axis"):
            V1 = m.attachment.tolist()
            u = ((m.attachment - m.insertion) / np.linalg.norm(m.attachment - m.insertion)).tolist()
            wa = np.asarray(m.width_axis, float).tolist()
            n = np.cross(u, wa).tolist()
            rs = float(np.linalg.norm(m.attachment - m.insertion))
            for i, P in enumerate(V):
                if not movable[i]:
                    continue
                q = [P[0] - V1[0], P[1] - V1[1], P[2] - V1[2]]
                sd = -sum(a * b for a, b in zip(q, u))
                cw = sum(a * b for a, b in zip(q, wa))
                h = sum(a * b for a, b in zip(q, n))
                if sd <= 0 or sd >= m.rf_mm or abs(cw) >= m.width_mm / 2 or abs(h) >= m.depth_mm:
                    continue
                R = math.cos((1 - sd / rs) * math.pi / 2) if sd <= rs else math.cos((sd - rs) / (m.rf_mm - rs) * math.pi / 2)
                w = k * math.cos(math.pi / 2 * abs(cw) / (m.width_mm / 2)) * R * math.cos(math.pi / 2 * abs(h) / m.depth_mm)
                w *= sd if form == "paper" else 1.0
                for c in range(3):
                    out[i][c] += w * u[c]
        else:
            V1 = m.attachment.tolist()
            ax = (m.insertion - m.attachment) / np.linalg.norm(m.insertion - m.attachment)
            half = math.radians(m.zone_deg) / 2
            for i, P in enumerate(V):
                if not movable[i]:
                    continue
                t = [V1[0] - P[0], V1[1] - P[1], V1[2] - P[2]]
                D = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
                if D == 0 or D > m.rf_mm:
                    continue
                mu = math.acos(max(-1.0, min(1.0, -(t[0] * ax[0] + t[1] * ax[1] + t[2] * ax[2]) / D)))
                if mu >= half:
                    continue
                A = math.cos(mu / half * math.pi / 2)
                R = math.cos((1 - D / m.rs_mm) * math.pi / 2) if D <= m.rs_mm else math.cos((D - m.rs_mm) / (m.rf_mm - m.rs_mm) * math.pi / 2)
                w = k * A * R / (D if form == "waters" else 1.0)
                for c in range(3):
                    out[i][c] += w * t[c]
    for lid in lids:
        a = (closure or {}).get(lid.side, 0.0)
        for i, ang in zip(lid.idx.tolist(), lid.turn.tolist()):
            th = a * ang
            p = np.array(V[i]) - lid.centre
            kx = np.array([1.0, 0.0, 0.0])
            r = p * math.cos(th) + np.cross(kx, p) * math.sin(th) + kx * (kx @ p) * (1 - math.cos(th)) + lid.centre
            for c in range(3):
                out[i][c] += r[c] - V[i][c]
    if share is not None:  # the rig's muscle share per vertex (the deep mouth cavity fades out), an input
        for i, w in enumerate(share.tolist()):
            if w != 1.0:
                for c in range(3):
                    out[i][c] = V[i][c] + w * (out[i][c] - V[i][c])
    a0 = np.asarray(model.jaw_axis[0], float)
    kx = np.asarray(model.jaw_axis[1], float) - a0
    kx = kx / np.linalg.norm(kx)
    if kx[0] < 0:
        kx = -kx
    for i, P in enumerate(V):
        w = model.jaw_weights[i]
        if w <= 0:
            continue
        th = w * math.radians(jaw_deg)
        p = np.array(P) - a0
        r = p * math.cos(th) + np.cross(kx, p) * math.sin(th) + kx * (kx @ p) * (1 - math.cos(th)) + a0
        for c in range(3):
            out[i][c] += r[c] - P[c]
    return np.array(out)


def _best(fn) -> tuple[float, object]:
    return best_of(fn, REPEATS)


def run() -> list[dict]:
    from workbench.generic.model import default_card_path, load_model

    model = load_model(default_card_path())
    t = time.perf_counter()
    rig = ExpressionRig(model)
    t_build = time.perf_counter() - t
    expr = _all_muscles(model)
    rig.fold_guard = False  # the Waters + jaw frame itself, comparable with the reference
    t_ours, (X, _, _) = _best(lambda: rig.driven(expr))
    rig.fold_guard = True
    t_guard, _ = _best(lambda: rig.driven(expr))
    smile = load_presets()["smile"]
    t_smile, _ = _best(lambda: rig.driven(smile))
    acts, _ = activations_for(expr, [m.name for m in model.muscles])
    K = contractions(acts, model.muscles, rig.gains, rig.form)
    bulge = {m.name: rig.gains.bulge_of(m.name) for m in model.muscles}
    t_pure, dM = _best(lambda: expression_displacement(model.V, model.muscles, K, rig.form, rig.movable, bulge=bulge))
    t = time.perf_counter()
    closure = {side: acts.get(f"orbicularis_oculi_{side}", 0.0) for side in ("l", "r")}
    Xref = reference_frame(model, K, expr.jaw_deg, rig.form, rig.movable, bulge, rig.lids, closure, rig.muscle_share)
    t_ref = time.perf_counter() - t
    err = float(np.abs(X - Xref).max())
    n = len(model.V)
    rows = [
        {"figure": f"expression frame, {len(model.muscles)} muscles + jaw, {n} vertices", "unit": "ms",
         "ours": 1e3 * t_ours, "peer": 1e3 * t_ref, "peer_name": "per-vertex Python loops", "target": "<= 16"},
        {"figure": "same frame with the fold guard (it folds: guard active)", "unit": "ms", "ours": 1e3 * t_guard,
         "peer": None, "peer_name": None, "target": None},
        {"figure": "smile preset frame with the fold guard (guard active)", "unit": "ms", "ours": 1e3 * t_smile,
         "peer": None, "peer_name": None, "target": None},
        {"figure": "max |ours - reference| of that frame", "unit": "mm", "ours": err, "peer": None,
         "peer_name": None, "target": "< 1e-9"},
        {"figure": "muscles only: cached K=1 basis (sparse) vs pure function per call", "unit": "ms",
         "ours": 1e3 * _best(lambda: rig.muscle_displacement(expr))[0], "peer": 1e3 * t_pure,
         "peer_name": "expression_displacement", "target": None},
        {"figure": "rig build per head (springs, basis, vertex sets), once", "unit": "ms", "ours": 1e3 * t_build,
         "peer": None, "peer_name": None, "target": None},
    ]
    jaw = Expression("jaw20", {}, 20.0)
    t = time.perf_counter()
    posed = rig.pose(jaw)
    t_relax = time.perf_counter() - t
    r = posed.relaxation
    free = int(len(model.V) - rig.pinned(posed.driven, np.zeros_like(rig.V)).sum())
    rows += [
        {"figure": f"spring relaxation, jaw 20 deg ({free} free vertices)", "unit": "ms", "ours": 1e3 * t_relax,
         "peer": None, "peer_name": None, "target": None},
        {"figure": "spring relaxation steps (converged)" if r.converged else "spring relaxation steps (NOT converged)",
         "unit": "steps", "ours": float(r.steps), "peer": None, "peer_name": None, "target": None},
        {"figure": "spring time step / stability bound", "unit": "ms", "ours": 1e3 * r.dt, "peer": 1e3 * r.dt_max,
         "peer_name": "bound", "target": None},
    ]
    return rows


if __name__ == "__main__":
    for r in run():
        peer = "" if r["peer"] is None else f"  {r['peer_name']}: {r['peer']:.4g}"
        print(f"{r['figure']:<60} {r['ours']:.4g} {r['unit']}{peer}  target {r['target']}")

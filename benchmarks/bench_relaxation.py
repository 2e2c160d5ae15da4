"""Benchmark: one step of the mass-spring relaxation (Eq. (12)-(13)) against one SciPy CSR mat-vec over the same springs.

Ours: :func:`workbench.expression.springs.relax_many` on the shipped ~24k-vertex head, the time
of a whole relaxation divided by its steps (setup included). Peer, in the same run: one sparse
product ``B @ s`` with SciPy's CSR, B the (#free, #springs) signed incidence of the relaxation's
free vertices on the springs touching them and s (#springs, 3) one force per spring: the
scatter every step must do at least. A step also gathers the spring vectors (about as much
again) and, with fold-free steps, tests the triangles the margin bound cannot clear and halves
the steps of the vertices that would fold (``fold_free.py``). Target: ours/peer <= 2.

Rows: the 20-degree jaw opening alone and the eleven non-neutral presets relaxed in one batched
solve (the expressions stage's case), each with and without fold-free steps; for the batch the
peer is the sum over presets of its steps times its own mat-vec, per preset-step. Without the
fold test the rows show the step's own arithmetic; a single small relaxation (a few thousand
springs) pays NumPy's per-call overhead, which the batch shares out. Mat-vec times are the best of
``REPEATS`` runs, relaxations the best of ``RELAX_REPEATS``.
"""

from __future__ import annotations

import numpy as np
from benchmarks.timing import best_of

from workbench.expression.pose import ExpressionRig
from workbench.expression.presets import Expression, load_presets
from workbench.expression.springs import relax_many

REPEATS = 50
RELAX_REPEATS = 2
PRESETS = ("smile", "broad_smile", "surprise", "anger", "sadness", "disgust", "fear", "pucker", "jaw_open", "blink", "brow_raise")


def _shape(rig: ExpressionRig, expr: Expression):
    """Driven positions and held vertices of one expression, as :meth:`ExpressionRig.pose_many` relaxes it."""
    X, dM, _ = rig.driven(expr)
    near = rig.near_stretched(rig.V + dM) if rig.spring_weight is not None and dM.any() else None
    return X, rig.pinned(X, dM, near)


def _matvec_s(rig: ExpressionRig, pinned: np.ndarray) -> float:
    """Best time (s) of one CSR product B @ s over the springs touching the free vertices."""
    free = ~pinned
    E = rig.network.E
    act = np.flatnonzero(free[E[:, 0]] | free[E[:, 1]])
    B = rig.network.incidence[np.flatnonzero(free)][:, act].tocsr()
    s = np.random.default_rng(0).normal(size=(act.size, 3))
    return best_of(lambda: B @ s, REPEATS)[0]


def _row(figure: str, ours_ms: float, peer_ms: float) -> dict:
    return {"figure": figure, "unit": "ms/step", "ours": ours_ms, "peer": peer_ms,
            "peer_name": "scipy CSR mat-vec", "target": "ours/peer <= 2"}


def run() -> list[dict]:
    from workbench.generic.model import default_card_path, load_model

    rig = ExpressionRig(load_model(default_card_path()))
    o = rig.springs
    X, pinned = _shape(rig, Expression("jaw20", {}, 20.0))
    nfree = int((~pinned).sum())
    rows = []
    for fold_free in (True, False):
        t, (r,) = best_of(lambda: relax_many(rig.network, [X], [pinned], o, fold_free), RELAX_REPEATS)
        label = "fold-free steps" if fold_free else "no fold test"
        rows.append(_row(f"relaxation step, jaw 20 deg, {nfree} free, {label} ({r.steps} steps)",
                         1e3 * t / r.steps, 1e3 * _matvec_s(rig, pinned)))
    lib = load_presets()
    shapes = [_shape(rig, lib[n]) for n in PRESETS]
    matvec = [_matvec_s(rig, s[1]) for s in shapes]
    for fold_free in (True, False):
        t, res = best_of(lambda: relax_many(rig.network, [s[0] for s in shapes], [s[1] for s in shapes], o, fold_free),
                         RELAX_REPEATS)
        steps = sum(r.steps for r in res)
        peer = sum(r.steps * m for r, m in zip(res, matvec))
        label = "fold-free steps" if fold_free else "no fold test"
        rows.append(_row(f"relaxation step, {len(PRESETS)} presets batched, {label} ({steps} preset-steps, {1e3 * t:.0f} ms)",
                         1e3 * t / steps, 1e3 * peer / steps))
    return rows


if __name__ == "__main__":
    for r in run():
        print(f"{r['figure']:<80} {r['ours']:.4g} {r['unit']}  {r['peer_name']}: {r['peer']:.4g}  "
              f"ratio {r['ours'] / r['peer']:.2f}  target {r['target']}")

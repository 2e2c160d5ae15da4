"""Benchmark: ARKit blendshapes, one frame's evaluation and a whole take's export.

Ours: :meth:`workbench.expression.arkit.Blendshapes.evaluate` (a sparse product over the
shapes' non-zero deltas) for one frame of the 52 shapes on the shipped ~24k-vertex head; the
peer, in the same run, is NumPy's dense ``einsum`` of the same weights and deltas. Then
:func:`workbench.commands.animate.write_animation`: a 60 s take at 60 fps (3600 frames, seeded
random weights and head turns) written as a .glb with the 52 morph targets. Targets: one frame
<= 1 ms, the take <= 5 s.
"""

from __future__ import annotations

import csv
import tempfile
import time
from pathlib import Path

import numpy as np
from benchmarks.timing import best_of

from workbench.expression import arkit
from workbench.expression.pose import ExpressionRig

REPEATS = 200


def _take(path: Path, seconds: float = 60.0, fps: int = 60) -> None:
    """A seeded random Live Link Face take of ``seconds`` at ``fps``."""
    rng = np.random.default_rng(0)
    cols = ["Timecode", "BlendShapeCount"] + [n[0].upper() + n[1:] for n in arkit.NAMES] + ["HeadYaw", "HeadPitch", "HeadRoll"]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for k in range(int(seconds * fps)):
            s, fr = divmod(k, fps)
            w.writerow([f"10:{s // 60:02d}:{s % 60:02d}:{fr:02d}.000", 52, *np.round(rng.random(52) * 0.5, 4), *np.round(rng.normal(0, 0.1, 3), 4)])


def run() -> list[dict]:
    from workbench.commands.animate import write_animation
    from workbench.generic.model import default_card_path, load_model

    rig = ExpressionRig(load_model(default_card_path()))
    bs = arkit.bake(rig, arkit.load_table())
    w = np.random.default_rng(1).random(len(bs.names))
    ours, _ = best_of(lambda: bs.evaluate(w), REPEATS)
    peer, _ = best_of(lambda: bs.V + np.einsum("k,kij->ij", w, bs.D), REPEATS)
    rows = [{"figure": f"one frame, 52 ARKit shapes, {len(bs.V)} vertices", "unit": "ms", "ours": 1e3 * ours, "peer": 1e3 * peer,
             "peer_name": "numpy dense einsum", "target": "<= 1 ms"}]
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        (run_dir / "blendshapes").mkdir(parents=True)
        np.savez(run_dir / "blendshapes" / "arkit.npz", names=np.array(bs.names), base=bs.V, deltas=bs.D)
        (run_dir / "blendshapes" / "manifest.json").write_text("{}")  # a finished stage, as far as the reader asks
        (run_dir / "config.yaml").write_text(f"generic: {default_card_path()}\nstages: [blendshapes]\n")
        take = Path(tmp) / "take.csv"
        _take(take)
        t0 = time.perf_counter()
        info = write_animation(run_dir, take, Path(tmp) / "take.glb")
        took = time.perf_counter() - t0
    rows.append({"figure": f"export a {info['seconds']:.0f} s take at {info['fps']:g} fps ({info['frames']} frames) as .glb",
                 "unit": "s", "ours": took, "peer": None, "peer_name": None, "target": "<= 5 s"})
    return rows


if __name__ == "__main__":
    for r in run():
        peer = f"  {r['peer_name']}: {r['peer']:.4g}" if r["peer"] is not None else ""
        print(f"{r['figure']:<70} {r['ours']:.4g} {r['unit']}{peer}  target {r['target']}")

"""Pose one Waters linear muscle on the generic head: the left zygomatic major pulls the mouth corner.

A linear muscle runs from its attachment (on the cheekbone, fixed) to its insertion (in the
skin at the mouth corner). Contracting it moves the skin inside its cone of influence towards
the attachment, most near the insertion and not at all beyond its fall-off radius (Waters 1987).
Writes ``OUT_DIR/neutral.ply`` and ``OUT_DIR/posed.ply`` (same triangles, moved vertices).

    python examples/pose_muscle.py [OUT_DIR] [CONTRACTION_MM]      # defaults: a temporary folder, 12 mm
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

from workbench.expression.muscles import linear_muscle_displacement
from workbench.generic.model import default_card_path, load_model
from workbench.io.mesh import write_ply

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="pose_muscle_"))
K = float(sys.argv[2]) if len(sys.argv) > 2 else 12.0  # contraction, mm (Waters' unit-direction form)
out.mkdir(parents=True, exist_ok=True)
model = load_model(default_card_path())
muscle = model.muscle("zygomatic_major_l")

dV = linear_muscle_displacement(model.V, muscle, K, form="waters")  # (#V, 3) mm
posed = model.V + dV
moved = np.linalg.norm(dV, axis=1)
corner = model.landmarks["54"]  # iBUG 54: the subject's left mouth corner
print(f"{muscle.name}: {np.count_nonzero(moved)} of {len(moved)} vertices move, at most {moved.max():.2f} mm")
print(f"left mouth corner moves {moved[corner]:.2f} mm, right corner {moved[model.landmarks['48']]:.2f} mm")

write_ply(out / "neutral.ply", model.V, model.F)
write_ply(out / "posed.ply", posed, model.F)
print(f"written: {out / 'neutral.ply'}, {out / 'posed.ply'}")

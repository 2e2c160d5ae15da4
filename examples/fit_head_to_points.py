"""Fit the generic head to 3D landmark points: a similarity, then an RBF warp of every vertex.

The target points here are the generic head's own landmarks, scaled, turned and widened: the
shape of "another person" whose landmarks were triangulated. The fit maps each generic
landmark onto its target exactly (no smoothing) and carries the rest of the mesh along.
Writes ``OUT_DIR/fitted.ply`` (the warped head) and ``OUT_DIR/targets.json`` (the points).

    python examples/fit_head_to_points.py [OUT_DIR]      # default: a new temporary folder
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from workbench.fit.model_fit import fit_model
from workbench.generic.model import default_card_path, load_model
from workbench.io.jsonfile import write_json
from workbench.io.mesh import write_ply

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="fit_head_"))
out.mkdir(parents=True, exist_ok=True)
model = load_model(default_card_path())
names, P = model.landmark_positions()  # (n, 3) mm on the generic head

# "Another person": 8 % larger, the face 6 % wider, turned 10 degrees, moved 30 mm.
wider = P * np.array([1.06, 1.0, 1.0])
R = Rotation.from_euler("y", 10, degrees=True).as_matrix()
targets = 1.08 * wider @ R.T + np.array([30.0, -5.0, 12.0])
points = dict(zip(names, targets))

fitted, fit = fit_model(model, points)  # similarity (Umeyama) + RBF, phi(r) = -r, affine term
residual = np.linalg.norm(fitted.V[[fitted.landmarks[n] for n in names]] - targets, axis=1)
print(f"{len(names)} landmarks, {len(fitted.V)} vertices; landmark residual max {residual.max():.2e} mm")
print(f"similarity scale {fit.similarity.scale:.4f}: the similarity takes part of the widening, the RBF the rest")

write_ply(out / "fitted.ply", fitted.V, fitted.F)
write_json(out / "targets.json", {n: [float(v) for v in x] for n, x in points.items()})
print(f"written: {out / 'fitted.ply'}, {out / 'targets.json'}")

"""Calibrate a camera rig from photographs of a 3D calibration object (DLT + bundle adjustment).

The shipped sample rig's cameras each photographed a two-plane ChArUco object of known geometry.
The corners are detected in every image, each camera's projection matrix is estimated by DLT
from its 3D-2D correspondences, and all cameras are refined jointly. The calibrated cameras go
to ``OUT_DIR/rig.yaml``; the result is compared with the rig's ground truth.

    python examples/calibrate_rig.py [OUT_DIR]      # default: a new temporary folder
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

from workbench.calib.observations import OBJECT, Observations
from workbench.calib.solve import calibrate
from workbench.calib.targets import detect_object, object_corners_world
from workbench.io.images import read_gray
from workbench.core.camera import Camera
from workbench.rig.rigfile import camera_entry, load_rig, write_rig

SAMPLE = Path(__file__).resolve().parents[1] / "sample_rigs" / "synthetic_3cam"

out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="calibrate_rig_"))
out.mkdir(parents=True, exist_ok=True)
rig = load_rig(SAMPLE / "rig.yaml")
target = rig.doc.calibration.object
X = object_corners_world(target.planes)  # (N, 3) mm, indexed by corner id

templates, parts = [], []  # templates: name, size and lens model; K, R, t are unknown
for i, e in enumerate(rig.entries("capture")):
    templates.append(Camera(e.name, e.width, e.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4), e.model))
    gray = read_gray(rig.resolve(target.images[e.name]))
    d = detect_object(gray, target.planes, target.dictionary)
    parts.append(Observations.of(i, OBJECT, d.ids, X[d.ids], d.uv))
    print(f"{e.name}: {len(d.ids)} corners")

solution = calibrate(templates, Observations.concat(parts), n_boards=0, method="dlt")
write_rig(out / "rig.yaml", {"units": "mm", "cameras": [camera_entry(c) for c in solution.cameras]})

truth = {c.name: c for c in load_rig(SAMPLE / "ground_truth" / "rig.yaml").cameras("capture")}
for c in solution.cameras:
    t = truth[c.name]
    print(f"{c.name}: RMS {solution.rms_px[c.name]:.3f} px, focal {c.K[0, 0]:.1f} px (true {t.K[0, 0]:.1f}), "
          f"centre off by {np.linalg.norm(c.center - t.center):.2f} mm")
print(f"written: {out / 'rig.yaml'}")

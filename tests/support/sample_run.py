"""A small finished run folder of the shipped sample rig for the viz and export tests (built once per process).

The rig gets the TRUE calibration from its ground truth (no calibrate stage: faster, and the
fitted mesh then matches the rig's masks), the texture is baked small and two presets are posed.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path


from workbench.io.yamlfile import read_yaml, write_yaml

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "sample_rigs" / "synthetic_3cam"
PRESETS = ("neutral", "jaw_open")


def calibrated_rig(folder: Path) -> Path:
    """rig.yaml in ``folder``: the sample rig's cameras with their true K, dist, R, t (absolute paths)."""
    doc = read_yaml(SAMPLE / "rig.yaml")
    truth = {c["name"]: c for c in read_yaml(SAMPLE / "ground_truth" / "rig.yaml")["cameras"]}
    cams = []
    for c in doc["cameras"]:
        c = dict(c)
        for key in ("image", "mask", "landmarks"):
            if c.get(key):
                c[key] = str(SAMPLE / c[key])
        c.update({k: truth[c["name"]][k] for k in ("K", "dist", "R", "t", "model")})
        cams.append(c)
    path = folder / "rig.yaml"
    write_yaml(path, {"units": "mm", "cameras": cams, "ground_truth": str(SAMPLE / "ground_truth")})
    return path


@functools.lru_cache(maxsize=1)
def _build() -> Path:
    from workbench.config import load_pipeline
    from workbench.pipeline import run_pipeline
    from workbench.stages import blendshapes, expressions, export, fit, landmarks, texture, triangulate

    folder = Path(tempfile.mkdtemp(prefix="viz-run-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    rig = calibrated_rig(folder)
    registry = (landmarks, triangulate, fit, texture, expressions, blendshapes, export)
    write_yaml(folder / "pipe.yaml", {
        "name": "viz", "rig": str(rig), "stages": [m.NAME for m in registry],
        "triangulate": {"colmap_check": False, "overlays": False},
        "fit": {"heatmap_png": False},
        "texture": {"bake": {"resolution": 256}, "evaluate": {"heldout_supersample": 1}},
        "expressions": {"presets": list(PRESETS), "sheet": False, "fps": 2,
                        "timeline": [[0.0, PRESETS[0]], [1.0, PRESETS[1]], [2.0, PRESETS[0]]]},
        "blendshapes": {"sheet": False, "combinations": 0},  # the mixes are the sample run's figure, not these tests'
    })
    run_pipeline(load_pipeline(folder / "pipe.yaml", registry), registry, folder / "run")
    return folder / "run"


def sample_run() -> Path:
    """The run folder of the sample pipeline (built once per process)."""
    return _build()

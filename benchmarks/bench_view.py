"""Headless snapshots and glTF export on the shipped generic head (24k vertices, 48k triangles).

Rows: a snapshot of the head with its muscles, jaw axis and 72k spring edges (800 x 800,
supersample 2: ray-cast meshes + depth-tested lines), the line drawing alone (projection,
half-pixel sampling, depth test) in segments per second, and writing a .glb with a 1024^2
texture and 12 morph targets.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np

from benchmarks.timing import best_of


def run() -> list[dict]:
    from workbench.generic.model import default_card_path, load_model
    from workbench.io.gltf import GlbMesh, write_glb
    from workbench.render.layers import Layer, MeshItem, jaw_axis_item, spring_item
    from workbench.render.snapshot import draw_lines, framing_camera, snapshot
    from workbench.stages.runfolder import muscle_items

    m = load_model(default_card_path())
    springs = spring_item(m.V, m.F)
    layers = [Layer("generic", (MeshItem(m.V, m.F),)), Layer("muscles", tuple(muscle_items(m.muscles))),
              Layer("jaw_axis", (jaw_axis_item(m.jaw_axis),)), Layer("springs", (springs,))]
    cam = framing_camera(layers, (800, 800))
    snapshot(layers, cam)  # warm: BVH and ray cache
    t_snap, _ = best_of(lambda: snapshot(layers, cam))
    img = np.zeros((800, 800, 3), np.uint8)
    depth = np.full((800, 800), np.inf)
    t_lines, _ = best_of(lambda: draw_lines(img, depth, cam, springs.P, springs.E, (1, 1, 1), 2.0))

    rng = np.random.default_rng(0)
    png = cv2.imencode(".png", rng.integers(0, 255, (1024, 1024, 3), dtype=np.uint8))[1].tobytes()
    targets = {f"t{k}": m.V + rng.normal(0, 1, m.V.shape) for k in range(12)}
    anim = (np.linspace(0, 2, 51), rng.uniform(0, 1, (51, 12)))
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "head.glb"
        t_glb, _ = best_of(lambda: write_glb(out, GlbMesh(m.V, m.F, m.UV, m.FUV, png, targets, anim)), repeat=2)
        mb = out.stat().st_size / 1e6
    return [
        {"figure": "snapshot 800^2 s=2: head + muscles + jaw axis + springs", "unit": "s", "ours": t_snap,
         "peer": None, "peer_name": None, "target": "< 3 s on 2 cores"},
        {"figure": f"depth-tested line drawing ({len(springs.E)} spring edges)", "unit": "M segments/s",
         "ours": len(springs.E) / t_lines / 1e6, "peer": None, "peer_name": None, "target": None},
        {"figure": "write .glb (texture 1024^2, 12 morph targets, 51 keys)", "unit": "s", "ours": t_glb,
         "peer": None, "peer_name": None, "target": "< 2 s"},
        {"figure": "  its size", "unit": "MB", "ours": mb, "peer": None, "peer_name": None, "target": None},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "view", **r} for r in run()]))

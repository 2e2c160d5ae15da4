"""Bake a texture atlas from calibrated photographs: every texel takes the colour the views saw.

The generic head is "photographed" from five directions by the workbench's ray-cast renderer,
painted with a known smooth colour pattern (unlit). The bake projects every texel's surface
point into the views that see it (back faces, occlusion and the masks are tested) and blends
their colours. Because the true colour of every texel is known here, the result is scored.
Writes ``OUT_DIR/texture.png`` (the bake), ``truth.png`` (the true atlas) and ``sampled.png``
(the texels some view saw).

    python examples/bake_texture.py [OUT_DIR]      # default: a new temporary folder
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

from workbench.generic.model import default_card_path, load_model
from workbench.io.images import write_png
from workbench.render import render
from workbench.render.views import bounding_sphere, orbit_camera
from workbench.texture.atlas import rasterize, surface_samples
from workbench.texture.bake import BakeOptions, View, bake

RES = 512  # texels per side of the atlas


def paint(P: np.ndarray) -> np.ndarray:
    """The true surface colour (N, 3) in [0, 1] of points P (N, 3) mm: smooth stripes."""
    p = P / 25.0
    return 0.5 + 0.4 * np.column_stack([np.sin(p[:, 0]), np.cos(p[:, 1]), np.sin(p[:, 2] + p[:, 0])])


out = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="bake_texture_"))
out.mkdir(parents=True, exist_ok=True)
m = load_model(default_card_path())
centre, radius = bounding_sphere(m.V)
views = []
for azimuth in (-80, -40, 0, 40, 80):
    cam = orbit_camera(centre, radius, azimuth, 10.0, size=512, name=f"az{azimuth}")
    photo = render(m.V, m.F, cam, albedo_fn=paint, ambient=1.0, supersample=2)
    views.append(View(cam, photo.rgb, photo.mask))

coverage = rasterize(m.UV, m.FUV, RES)
result = bake(m.V, m.F, m.UV, m.FUV, views, BakeOptions(resolution=RES, silhouette_warp=False), coverage)

truth = np.zeros((RES, RES, 3), np.uint8)
inside = coverage.tri >= 0
P, _ = surface_samples(m.V, m.F, coverage.tri[inside], coverage.bary[inside])
truth[inside] = np.clip(np.rint(paint(P.astype(np.float64)) * 255), 0, 255).astype(np.uint8)
err = result.texture[result.sampled].astype(float) - truth[result.sampled]
psnr = 10 * np.log10(255.0**2 / np.mean(err**2))
print(f"{result.sampled.sum() / inside.sum():.0%} of the atlas seen; PSNR vs the true colours {psnr:.1f} dB")

write_png(out / "texture.png", result.texture)
write_png(out / "truth.png", truth)
write_png(out / "sampled.png", result.sampled.astype(np.uint8) * 255)
print(f"written: {out}/texture.png, truth.png, sampled.png")

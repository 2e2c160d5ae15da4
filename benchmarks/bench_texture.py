"""Texture bake speed: a 2048x2048 atlas baked from 3 views of the ICT-FaceKit head.

Rows: the bake time (atlas rasterisation precomputed: it depends on the generic model's atlas
only and is reused across individuals and bakes), the rasterisation itself, and the rays per
second the bake reaches (occlusion + depth-map rays) next to the raw Open3D RaycastingScene
figure for the same number of coherent rays on the same mesh.

Run alone: ``PYTHONPATH=. python benchmarks/bench_texture.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny dense solves; threads only contend

import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", REPO.parent / "shared" / "assets"))
ICT_OBJ = ASSETS / "ict_facekit" / "generic_neutral_mesh.obj"
CACHE = Path("/tmp/workbench_tex_ict_atlas_v2.npz")
RES = 2048


def _head():
    from workbench.io.mesh import read_obj
    from workbench.generic.builder import uv_atlas

    if CACHE.is_file():
        d = np.load(CACHE)
        return d["V"], d["F"], d["UV"], d["FUV"]
    V, F, _, _ = read_obj(ICT_OBJ)
    F = F[np.all(F < 14062, axis=1)]
    V = V[:14062] * 10.0
    UV, FUV = uv_atlas(V, F)
    np.savez(CACHE, V=V, F=F, UV=UV, FUV=FUV)
    return V, F, UV, FUV


def _camera(name, eye, size=1024, f=2200.0):
    from workbench.rig.camera import Camera

    eye = np.asarray(eye, dtype=np.float64)
    z = -eye / np.linalg.norm(eye)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.vstack([x, np.cross(z, x), z])
    K = np.array([[f, 0, (size - 1) / 2], [0, f, (size - 1) / 2], [0, 0, 1]])
    return Camera(name, size, size, K, R, -R @ eye, dist=np.array([-0.05, 0.01, 0.0, 0.0]), model="OPENCV")


def _photo(scene, cam):
    d = cam.rays(cam.pixel_grid())
    h = scene.cast(cam.center, d)
    X = cam.center + np.where(h.hit[:, None], h.t[:, None], 0.0) * d
    img = 127.5 + 100 * np.sin(X / 40.0)
    img[~h.hit] = (0, 255, 0)
    shape = (cam.height, cam.width)
    return np.clip(img, 0, 255).astype(np.uint8).reshape(*shape, 3), h.hit.reshape(shape)


def run() -> list[dict]:
    import open3d as o3d

    from workbench.render.scene import RayScene
    from workbench.texture.atlas import rasterize
    from workbench.texture.bake import BakeOptions, View, bake

    if not ICT_OBJ.is_file() and not CACHE.is_file():
        return [{"figure": "texture bench skipped (ICT-FaceKit head absent)", "unit": "", "ours": float("nan"), "peer": None, "peer_name": None, "target": None}]
    V, F, UV, FUV = _head()
    scene = RayScene(V, F)
    cams = [_camera("front", (0, 0, 900)), _camera("left", (640, 0, 640)), _camera("right", (-640, 0, 640))]
    views = [View(c, *_photo(scene, c)) for c in cams]

    t = time.perf_counter()
    cov = rasterize(UV, FUV, RES)
    t_raster = time.perf_counter() - t
    opts = BakeOptions(resolution=RES)
    bake(V, F, UV, FUV, views, BakeOptions(resolution=64))  # warm-up (imports, BVH code paths)
    times = []
    for _ in range(2):
        t = time.perf_counter()
        b = bake(V, F, UV, FUV, views, opts, coverage=cov)
        times.append(time.perf_counter() - t)
    t_bake = min(times)
    rays = b.stats["rays"]

    # Raw RaycastingScene: the same number of coherent rays (pinhole grid) on the same mesh.
    raw = o3d.t.geometry.RaycastingScene()
    raw.add_triangles(o3d.core.Tensor(V.astype(np.float32)), o3d.core.Tensor(F.astype(np.uint32)))
    cam = cams[0]
    side = int(np.sqrt(rays / 3)) + 1
    rr = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        intrinsic_matrix=o3d.core.Tensor(cam.K * side / cam.width), extrinsic_matrix=o3d.core.Tensor(cam.cam_from_world), width_px=side, height_px=side)
    raw.cast_rays(rr)
    t = time.perf_counter()
    for _ in range(3):
        raw.cast_rays(rr)
    raw_rate = 3 * side * side / (time.perf_counter() - t)

    return [
        {"figure": f"bake {RES}x{RES} from 3 views (1024^2 images, {len(F)} triangles)", "unit": "s", "ours": round(t_bake, 3), "peer": None, "peer_name": None, "target": "<= 3 s on 2 cores"},
        {"figure": f"atlas rasterisation {RES}x{RES} (once per atlas)", "unit": "s", "ours": round(t_raster, 3), "peer": None, "peer_name": None, "target": None},
        {"figure": "rays per second in the bake (occlusion + depth maps)", "unit": "Mrays/s", "ours": round(rays / t_bake / 1e6, 2), "peer": round(raw_rate / 1e6, 2), "peer_name": "raw RaycastingScene.cast_rays, coherent", "target": None},
        {"figure": "rays cast per bake", "unit": "Mrays", "ours": round(rays / 1e6, 3), "peer": None, "peer_name": None, "target": None},
    ]


if __name__ == "__main__":
    rows = run()
    w = max(len(r["figure"]) for r in rows)
    print(f"{'figure':<{w}}  {'ours':>10}  {'peer':>10}  unit      target / peer")
    for r in rows:
        peer = "" if r["peer"] is None else f"{r['peer']:>10}"
        print(f"{r['figure']:<{w}}  {r['ours']:>10}  {peer:>10}  {r['unit']:<8}  {r['target'] or ''} {r['peer_name'] or ''}")

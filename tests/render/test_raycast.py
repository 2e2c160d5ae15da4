"""The renderer obeys the project's camera model: pixels, depth, distortion, materials."""

import numpy as np
import open3d as o3d
import pytest

from workbench.core.camera import Camera
from workbench.render import Scene, Surface, contact_sheet, render, sample_bilinear
from workbench.render.views import look_at

SIZE = 200


def _camera(dist=(0.0, 0.0, 0.0, 0.0), size=SIZE, f=400.0):
    R, t = look_at(np.array([0.0, 0.0, 1000.0]), np.zeros(3))
    K = np.array([[f, 0, (size - 1) / 2 + 3.0], [0, f, (size - 1) / 2 - 2.0], [0, 0, 1]])
    return Camera("c", size, size, K, R, t, np.array(dist), "OPENCV")


def _sphere(center, radius):
    s = o3d.geometry.TriangleMesh.create_sphere(radius=radius, resolution=30)
    return np.asarray(s.vertices) + center, np.asarray(s.triangles)


def _centroid(mask):
    v, u = np.nonzero(mask)
    return np.array([u.mean(), v.mean()])


def test_tiny_sphere_lands_on_projected_pixel_with_distortion():
    cam = _camera(dist=(-0.25, 0.08, 0.002, -0.001))
    X = np.array([[215.0, -200.0, 0.0]])  # far off-centre: distortion moves it by pixels
    V, F = _sphere(X[0], 6.0)
    r = render(V, F, cam, supersample=1)
    uv, _ = cam.project(X)
    pin = Camera("p", cam.width, cam.height, cam.K, cam.R, cam.t)
    uv_pin, _ = pin.project(X)
    assert np.linalg.norm(uv[0] - uv_pin[0]) > 1.5  # the test would notice a renderer ignoring distortion
    assert np.linalg.norm(_centroid(r.mask) - uv[0]) < 0.25
    r_pin = render(V, F, pin, supersample=1)
    assert np.linalg.norm(_centroid(r_pin.mask) - uv_pin[0]) < 0.25


def test_depth_is_camera_z_of_true_intersection():
    cam = _camera(dist=(-0.1, 0.02, 0.0, 0.0))
    # A tilted plane z = 50 + 0.3 x (world); camera looks down -z from z = 1000.
    V = np.array([[-400, -400, 50 - 120], [400, -400, 50 + 120], [400, 400, 50 + 120], [-400, 400, 50 - 120]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    r = render(V, F, cam, supersample=1)
    assert r.mask.all()
    uv = cam.pixel_grid(1)
    d = cam.rays(uv)
    C = cam.center
    s = (50 + 0.3 * C[0] - C[2]) / (d[:, 2] - 0.3 * d[:, 0])  # ray-plane intersection
    X = C + s[:, None] * d
    z_true = cam.to_camera(X)[:, 2]
    assert np.abs(r.depth.reshape(-1) - z_true).max() < 0.01
    # Normals face the camera and are the plane's.
    n = np.array([-0.3, 0, 1]) / np.linalg.norm([-0.3, 0, 1])
    assert np.abs(r.normal.reshape(-1, 3) @ n - 1).max() < 1e-6


def test_miss_buffers():
    cam = _camera()
    V, F = _sphere(np.zeros(3), 20.0)
    r = render(V, F, cam, background=(10, 20, 30))
    assert np.isinf(r.depth[0, 0]) and r.prim[0, 0] == -1 and not r.mask[0, 0] and r.surface[0, 0] == -1
    assert tuple(r.rgb[0, 0]) == (10, 20, 30)
    c = np.round(_centroid(r.mask)).astype(int)
    assert r.mask[c[1], c[0]] and r.depth[c[1], c[0]] == pytest.approx(1000 - 20, abs=0.5)
    # barycentrics reproduce the hit point's depth
    u, v = r.bary[c[1], c[0]]
    tri = V[F[r.prim[c[1], c[0]]]]
    p = (1 - u - v) * tri[0] + u * tri[1] + v * tri[2]
    assert cam.to_camera(p[None])[0, 2] == pytest.approx(r.depth[c[1], c[0]], abs=1e-3)


def test_texture_vertex_colours_solid_texture_and_surfaces():
    cam = _camera()
    quad = np.array([[-100, -100, 0], [100, -100, 0], [100, 100, 0], [-100, 100, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    tex = np.zeros((2, 2, 3), np.uint8)
    tex[0, 0] = (255, 0, 0)  # top-left texel: v near 1, u near 0 -> world (-x, +y)
    tex[1, 1] = (0, 0, 255)
    light = (0, 0, 1)  # head-on: shade = 1 exactly
    r = render(quad, F, cam, texture=tex, UV=UV, light_dir=light, ambient=0.0, supersample=1)
    uv, _ = cam.project(np.array([[-90.0, 90.0, 0.0], [90.0, -90.0, 0.0]]))
    (a, b) = np.round(uv).astype(int)
    assert tuple(r.rgb[a[1], a[0]]) == (255, 0, 0) and tuple(r.rgb[b[1], b[0]]) == (0, 0, 255)
    colors = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], float)
    r2 = render(quad, F, cam, vertex_colors=colors, light_dir=light, ambient=0.0, supersample=1)
    c = np.round(cam.project(np.array([[0.0, 0.0, 0.0]]))[0][0]).astype(int)
    assert np.allclose(r2.rgb[c[1], c[0]], 255 * (colors[0] + colors[2]) / 2, atol=3)
    r3 = render(quad, F, cam, albedo_fn=lambda P: np.where(P[:, :1] > 0, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]]), light_dir=light, ambient=0.0)
    assert r3.rgb[c[1], c[0] + 20, 1] == 255 and r3.rgb[c[1], c[0] - 20, 0] == 255
    # Two surfaces in one scene: the nearer wins and carries its own index and colour.
    front = Surface(quad * [0.2, 0.2, 1] + [0, 0, 10], F, color=(0.0, 1.0, 0.0))
    back = Surface(quad, F, color=(1.0, 0.0, 0.0))
    r4 = Scene([back, front]).render(cam, light_dir=light, ambient=0.0, supersample=1)
    assert r4.surface[c[1], c[0]] == 1 and tuple(r4.rgb[c[1], c[0]]) == (0, 255, 0)
    assert r4.surface[b[1], b[0]] == 0 and tuple(r4.rgb[b[1], b[0]]) == (255, 0, 0)


def test_supersampling_blends_edges_only():
    cam = _camera()
    V, F = _sphere(np.zeros(3), 40.0)
    r = render(V, F, cam, color=(1.0, 1.0, 1.0), light_dir=(0, 0, 1), ambient=1.0, supersample=3)
    g = r.rgb[:, :, 0].astype(int)
    partial = (g > 0) & (g < 255)
    assert partial.sum() > 20  # anti-aliased rim
    rim = np.zeros_like(r.mask)
    rim[1:-1, 1:-1] = r.mask[1:-1, 1:-1] != (r.mask[:-2, 1:-1] & r.mask[2:, 1:-1] & r.mask[1:-1, :-2] & r.mask[1:-1, 2:])
    inner = r.mask & ~rim
    assert (g[inner] >= 250).mean() > 0.99


def test_sample_bilinear_texel_centres_and_midpoints():
    img = np.array([[0.0, 10.0], [20.0, 30.0]])
    uv = np.array([[0.25, 0.75], [0.75, 0.25], [0.5, 0.5]])
    assert np.allclose(sample_bilinear(img, uv), [0.0, 30.0, 15.0])


def test_contact_sheet_layout():
    ims = [np.full((50, 100, 3), 200, np.uint8), np.zeros((80, 80), bool), np.full((10, 10), 7, np.uint8)]
    s = contact_sheet(ims, ["a", "b", "c"], cols=2, tile=64)
    assert s.shape == (2 * (64 + 24), 128, 3) and s.dtype == np.uint8
    assert s[32, 32, 0] == 200
    with pytest.raises(ValueError):
        contact_sheet(ims, ["a"])


def test_camera_directions_of_a_box_are_that_part_of_the_image_and_unit():
    from workbench.core.rayscene import camera_directions

    cam = Camera("c", 64, 48, np.array([[80.0, 0, 31.5], [0, 80.0, 23.5], [0, 0, 1]]), np.eye(3), np.zeros(3),
                 np.array([-0.2, 0.05, 0.001, -0.002]), "OPENCV")
    full = camera_directions(cam, 2).reshape(48 * 2, 64 * 2, 3)
    part = camera_directions(cam, 2, box=(10, 5, 30, 20)).reshape(15 * 2, 20 * 2, 3)
    assert np.array_equal(part, full[10:40, 20:60])
    assert not full.flags.writeable  # the cached grid cannot be changed by a caller
    fast = camera_directions(cam, box=(10, 5, 30, 20), step=4)
    assert np.abs(np.linalg.norm(fast, axis=1) - 1).max() < 1e-6
    assert np.abs(fast - camera_directions(cam, box=(10, 5, 30, 20))).max() < 1e-3
    with pytest.raises(ValueError):
        camera_directions(cam, 2, step=4)


def _whole_image(monkeypatch):
    """Make the renderer cast every pixel (the reference the box must reproduce)."""
    import workbench.render.raycast as rc

    monkeypatch.setattr(rc, "scene_box", lambda V, F, camera: (0, 0, camera.width, camera.height))


@pytest.mark.parametrize("supersample", [1, 2])
def test_box_render_is_the_whole_image_render(monkeypatch, supersample):
    """Rays only in the scene's box give the same picture and buffers as every pixel's rays, with a
    strong distortion and long edges (a coarse sphere: the edge points of scene_box matter)."""
    cam = _camera(dist=(-0.3, 0.1, 0.002, -0.001))
    s = o3d.geometry.TriangleMesh.create_sphere(radius=120.0, resolution=3)
    V, F = np.asarray(s.vertices) + [80.0, -60.0, 0.0], np.asarray(s.triangles)
    uv, _ = cam.project(V)
    assert np.linalg.norm(uv[F[:, 0]] - uv[F[:, 1]], axis=1).max() > 32  # edges long enough for edge points
    rgb = np.random.default_rng(0).integers(0, 255, (SIZE, SIZE, 3), dtype=np.uint8)
    boxed = render(V, F, cam, supersample=supersample, background=rgb, color=(0.2, 0.5, 0.9))
    from workbench.render.raycast import scene_box

    x0, y0, x1, y1 = scene_box(V, F, cam)
    assert 0 < (x1 - x0) * (y1 - y0) < 0.8 * SIZE * SIZE  # the box is a real part of the image
    _whole_image(monkeypatch)
    whole = render(V, F, cam, supersample=supersample, background=rgb, color=(0.2, 0.5, 0.9))
    for name in ("rgb", "depth", "normal", "mask", "prim", "bary", "surface"):
        assert np.array_equal(getattr(boxed, name), getattr(whole, name)), name


def test_scene_box_falls_back_to_the_whole_image_behind_the_camera():
    from workbench.render.raycast import scene_box

    cam = _camera()
    V = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 2000.0]])  # one corner behind the camera (z = 1000)
    assert scene_box(V, np.array([[0, 1, 2]]), cam) == (0, 0, SIZE, SIZE)
    V, F = _sphere(np.zeros(3), 20.0)
    x0, y0, x1, y1 = scene_box(V, F, cam)
    uv, _ = cam.project(V)
    assert x0 <= uv[:, 0].min() - 1 and x1 >= uv[:, 0].max() + 1 and y0 <= uv[:, 1].min() - 1 and y1 >= uv[:, 1].max() + 1


def test_render_materials_equals_one_render_per_material():
    cam = _camera(dist=(-0.1, 0.02, 0.0, 0.0))
    V, F = _sphere(np.zeros(3), 80.0)
    UV = (V[:, :2] / 160.0 + 0.5).clip(0, 1)
    rng = np.random.default_rng(1)
    textures = [rng.integers(0, 255, (32, 32, 3), dtype=np.uint8) for _ in range(2)]
    mats = [[Surface(V, F, texture=t, UV=UV)] for t in textures]
    both = Scene(mats[0]).render_materials(cam, mats, ambient=0.5, supersample=2)
    for m, r in zip(mats, both):
        one = Scene(m).render(cam, ambient=0.5, supersample=2)
        assert np.array_equal(one.rgb, r.rgb) and np.array_equal(one.depth, r.depth)
    assert not np.array_equal(both[0].rgb, both[1].rgb)

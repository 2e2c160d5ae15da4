"""Multi-view bake: a known surface colour seen by cameras comes back; padding; leakage."""

import numpy as np
import pytest

from tests.support.texture_scenes import albedo, ict_with_atlas, scene_camera, photograph, psnr, sphere_with_atlas
from workbench.core.rayscene import camera_directions
from workbench.texture.atlas import rasterize, surface_samples
from workbench.texture.bake import BakeOptions, View, bake, bake_variants, pad
from workbench.texture.viewmaps import RAY_STEP

R = 256
EYES = {"front": (0, 0, 600), "left": (480, 60, 360), "right": (-480, -40, 360)}


def _views(V, F, cams):
    return [View(c, *photograph(V, F, c)) for c in cams]


def _sphere_cams():
    # one camera with lens distortion: projection must apply it and the bake must follow
    return [scene_camera("front", EYES["front"], dist=(-0.08, 0.02, 0.001, -0.001)), scene_camera("left", EYES["left"]), scene_camera("right", EYES["right"])]


def _truth_psnr(V, F, UV, FUV, b, res):
    idx, tri, bary = rasterize(UV, FUV, res).flat()
    P, _ = surface_samples(V, F, tri, bary)
    m = b.sampled.reshape(-1)[idx]
    return psnr(albedo(P[m]), b.texture.reshape(-1, 3)[idx[m]]), m.mean()


@pytest.mark.parametrize("mode", ["weighted", "best_view"])
def test_bake_reproduces_a_known_texture(mode):
    V, F, UV, FUV = sphere_with_atlas()
    b = bake(V, F, UV, FUV, _views(V, F, _sphere_cams()), BakeOptions(resolution=R, mode=mode))
    p, seen = _truth_psnr(V, F, UV, FUV, b, R)
    assert p >= 30.0
    assert seen > 0.6
    assert b.stats["bg_leak_fraction"] < 0.01
    assert set(np.unique(b.source)) <= {-1, 0, 1, 2} and {0, 1, 2} <= set(np.unique(b.source))
    assert np.all(b.confidence[~b.sampled] == 0) and np.all(b.confidence[b.sampled] > 0)
    assert b.confidence.max() <= 1.0


def test_bake_reproduces_a_texture_image_texel_for_texel():
    """Cameras render a true texture image through the atlas; the bake gives it back.

    The true texture is continuous on the surface (as a real skin is), so a 3D seam between
    charts is not a colour edge in the photographs."""
    V, F, UV, FUV = sphere_with_atlas()
    cov = rasterize(UV, FUV, R)
    idx, tri, bary = cov.flat()
    P, _ = surface_samples(V, F, tri, bary)
    true_tex = np.zeros((R * R, 3), dtype=np.uint8)
    true_tex[idx] = np.clip(np.rint(albedo(P)), 0, 255)
    true_tex = pad(true_tex.reshape(R, R, 3), cov.covered)
    views = [View(c, *photograph(V, F, c, texture=true_tex, UV=UV, FUV=FUV)) for c in _sphere_cams()]
    b = bake(V, F, UV, FUV, views, BakeOptions(resolution=R, pad=False), coverage=cov)
    assert psnr(b.texture[b.sampled], true_tex[b.sampled]) >= 30.0
    assert b.sampled.sum() > 0.6 * b.covered.sum()


@pytest.mark.slow
def test_bake_reproduces_the_ict_head_texture():
    head = ict_with_atlas()
    if head is None:
        pytest.skip("third-party asset ict_facekit/generic_neutral_mesh.obj is absent (../shared/assets)")
    V, F, UV, FUV = head
    cams = [scene_camera(n, np.asarray(e) * 1.6, f=1400, size=(480, 480)) for n, e in EYES.items()]
    b = bake(V, F, UV, FUV, _views(V, F, cams), BakeOptions(resolution=512))
    p, seen = _truth_psnr(V, F, UV, FUV, b, 512)
    assert p >= 30.0
    assert seen > 0.3


def test_padding_fills_gutters_so_mip_levels_hold_no_background():
    V, F, UV, FUV = sphere_with_atlas()
    views = _views(V, F, _sphere_cams())
    raw = bake(V, F, UV, FUV, views, BakeOptions(resolution=R, pad=False))
    padded = pad(raw.texture, raw.sampled)  # what BakeOptions(pad=True) applies
    s = raw.sampled
    assert np.array_equal(raw.texture[s], padded[s])
    black = lambda t: np.all(t < 8, axis=-1)  # the albedo never goes below 27
    assert black(raw.texture).mean() > 0.1
    level = padded.astype(np.float64)
    for _ in range(4):  # 2x2 box mip levels 1..4
        level = 0.25 * (level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2])
        assert not black(level).any()


def test_pad_takes_the_nearest_sampled_texel():
    rng = np.random.default_rng(3)
    n = 48
    sampled = rng.random((n, n)) < 0.05
    ids = np.cumsum(sampled.reshape(-1)).reshape(n, n) * sampled  # 1..K at sampled texels
    tex = np.stack([ids % 256, ids // 256, np.zeros_like(ids)], axis=-1).astype(np.uint8)
    out = pad(tex, sampled)
    got = out[..., 0].astype(np.int64) + 256 * out[..., 1].astype(np.int64)  # the label each texel copied
    r, c = np.nonzero(sampled)
    rr, cc = np.mgrid[:n, :n]
    d_taken = np.hypot(rr - r[got - 1], cc - c[got - 1])
    d_best = np.min(np.hypot(rr[..., None] - r, cc[..., None] - c), axis=-1)
    assert np.all(got >= 1)
    assert np.all(d_taken <= d_best + 1.5)
    assert np.array_equal(out[sampled], tex[sampled])


def test_interpolated_pixel_rays_match_the_exact_camera_rays():
    cam = scene_camera("d", (0, 0, 600), size=(320, 240), f=300, dist=(-0.2, 0.05, 0.002, -0.001))
    exact = cam.rays(cam.pixel_grid())
    fast = camera_directions(cam, step=RAY_STEP).astype(np.float64)
    ang = np.linalg.norm(exact - fast, axis=1)  # radians, for small angles
    assert ang.max() * 300 < 0.05  # under a twentieth of a pixel (f = 300 px, strong barrel distortion)


def test_silhouette_warp_cuts_background_leakage_on_a_misfit_mesh():
    V, F, UV, FUV = sphere_with_atlas()
    views = _views(V, F, _sphere_cams())
    fat = V * 1.06 + [3.0, -2.0, 0.0]  # the "fit" is too large and off-centre
    cov = rasterize(UV, FUV, R)
    off = bake(fat, F, UV, FUV, views, BakeOptions(resolution=R, silhouette_warp=False), coverage=cov)
    on = bake(fat, F, UV, FUV, views, BakeOptions(resolution=R, silhouette_warp=True), coverage=cov)
    assert off.stats["bg_leak_fraction"] > 0.2
    assert on.stats["bg_leak_fraction"] <= 0.5 * off.stats["bg_leak_fraction"]
    assert on.sampled.sum() > off.sampled.sum()  # fewer samples rejected by the mask test


def test_regions_that_are_no_silhouette_are_left_out_of_the_leakage():
    """A mask cut across the 'neck' (lower cap of the sphere) is no silhouette: not counted as leakage."""
    V, F, UV, FUV = sphere_with_atlas()
    cams = _sphere_cams()
    views = []
    for c in cams:
        img, mask = photograph(V, F, c)
        below = c.project(np.array([[0.0, -70.0, 0.0]]))[0][0, 1]  # image row of the cut height y = -70 mm
        mask[int(below):] = False
        views.append(View(c, img, mask))
    neck = V[:, 1] < -60.0
    cov = rasterize(UV, FUV, R)
    plain = bake(V, F, UV, FUV, views, BakeOptions(resolution=R), coverage=cov)
    aware = bake(V, F, UV, FUV, views, BakeOptions(resolution=R), coverage=cov, not_silhouette=neck)
    assert plain.stats["bg_leak_fraction"] > 0.02
    assert aware.stats["bg_leak_fraction"] < 0.2 * plain.stats["bg_leak_fraction"]
    assert all(a["warp_sources"] < p["warp_sources"] for a, p in zip(aware.stats["views"], plain.stats["views"]))


def test_variants_baked_together_equal_separate_bakes():
    V, F, UV, FUV = sphere_with_atlas()
    views = _views(V * 1.04, F, _sphere_cams())
    cov = rasterize(UV, FUV, 128)
    opts = [BakeOptions(resolution=128, silhouette_warp=w, mode=m) for w, m in ((True, "weighted"), (False, "best_view"))]
    together = bake_variants(V, F, UV, FUV, views, opts, coverage=cov)
    for o, t in zip(opts, together):
        alone = bake(V, F, UV, FUV, views, o, coverage=cov)
        assert np.array_equal(alone.texture, t.texture) and np.array_equal(alone.source, t.source)
        assert alone.stats == t.stats
    with pytest.raises(ValueError, match="depth_jump_mm"):
        bake_variants(V, F, UV, FUV, views, [opts[0], BakeOptions(resolution=128, depth_jump_mm=3.0)], coverage=cov)


def test_a_failing_view_stops_the_bake_with_its_error_not_a_hang():
    V, F, UV, FUV = sphere_with_atlas()
    views = _views(V, F, _sphere_cams())
    bad = View(views[1].camera, views[1].image[:-1], None)  # one row short: that view raises
    with pytest.raises(ValueError, match="left: image is"):
        bake_variants(V, F, UV, FUV, [views[0], bad, views[2]], [BakeOptions(resolution=64), BakeOptions(resolution=64, silhouette_warp=False)])

"""Debug layers and headless snapshots of a real run folder: geometry of the layers and the picture's content."""

from __future__ import annotations

import numpy as np
import pytest
from tests.support.pictures import assert_legend_swatches
from tests.support.sample_run import PRESETS, sample_run

from workbench.cli import main as cli_main
from workbench.core.rayscene import RayScene
from workbench.errors import InputError
from workbench.generic.model import LinearMuscle, SheetMuscle
from workbench.io.images import read_image, read_mask
from workbench.render.layers import COLORS
from workbench.render.legend import PANEL_W
from workbench.render.snapshot import BACKGROUND, framing_camera, snapshot
from workbench.stages.runfolder import RunFolder, available, build_layers


@pytest.fixture(scope="module")
def run() -> RunFolder:
    return RunFolder(sample_run())


def rgb(name: str) -> np.ndarray:
    return np.array([round(255 * x) for x in COLORS[name]], dtype=np.uint8)


def test_every_layer_is_available_and_well_formed(run):
    have = available(run)
    assert have == ["cameras", "landmarks", "rays", "generic", "fitted", "textured", "heatmap", "muscles", "jaw_axis",
                    "springs"] + [f"preset:{p}" for p in PRESETS]
    L = {layer.name: layer for layer in build_layers(run)}
    assert all(L[f"preset:{p}"].group == "presets" and not L[f"preset:{p}"].visible for p in PRESETS)
    # frustum: the quad's corners project onto the image's outer pixel corners (distortion honoured)
    for cam, (lines, quad) in zip(run.cameras, zip(L["cameras"].items[::2], L["cameras"].items[1::2])):
        W, H = cam.width, cam.height
        assert np.allclose(cam.project(quad.V)[0], [[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]], atol=1e-6)
        assert np.allclose(lines.P[0], cam.center) and quad.texture.shape[2] == 3
    # rays: every ray passes through the pixel where its camera marked the landmark
    marks = run.marks
    P, E = L["rays"].items[0].P, L["rays"].items[0].E
    k = 0
    for v, cam in enumerate(marks.cameras):
        seen = np.flatnonzero(np.all(np.isfinite(marks.observed[v]), axis=1))
        mid = 0.5 * (P[E[k:k + seen.size, 0]] + P[E[k:k + seen.size, 1]])
        assert np.allclose(cam.project(mid)[0], marks.observed[v, seen], atol=1e-3)
        k += seen.size
    assert k == len(E)
    # muscles: one segment per linear muscle (V1 -> V2); sphincter points on their ellipses
    model = run.fitted
    lin = [m for m in model.muscles if isinstance(m, LinearMuscle)]
    seg, ell = L["muscles"].items
    sheets = [m for m in model.muscles if isinstance(m, SheetMuscle)]
    assert len(seg.E) == len(lin) + 4 * len(sheets) and np.allclose(seg.P[0], lin[0].attachment) and np.allclose(seg.P[1], lin[0].insertion)
    sph = [m for m in model.muscles if not isinstance(m, (LinearMuscle, SheetMuscle))][0]
    d = ell.P[:48] - sph.center
    assert np.allclose((d @ sph.axes[0] / sph.semi_axes_mm[0]) ** 2 + (d @ sph.axes[1] / sph.semi_axes_mm[1]) ** 2, 1.0)
    springs = L["springs"].items[0]
    assert len(springs.E) == len(model.F) * 3 // 2  # closed manifold: E = 3F/2
    assert len(np.unique(np.sort(springs.E, axis=1), axis=0)) == len(springs.E)


def test_unknown_layer_is_bad_input(run):
    with pytest.raises(InputError, match="available: cameras"):
        build_layers(run, ["fitted", "wireframe"])


def front(layers, size=160):
    return framing_camera(layers, (size, size), azimuth_deg=0.0, elevation_deg=0.0)


def test_head_covers_the_expected_region(run):
    layers = build_layers(run, ["fitted"])
    img = snapshot(layers, front(layers), supersample=1)
    fg = np.any(img != BACKGROUND, axis=2)
    ys, xs = np.nonzero(fg)
    # the framing sphere (half the largest box side, the head's height) spans 1/1.1 of the view
    assert 0.80 * 160 < ys.max() - ys.min() + 1 < 0.95 * 160
    assert abs(xs.mean() - 79.5) < 8 and abs(ys.mean() - 79.5) < 12
    assert not fg[:4].any() and not fg[-4:].any() and not fg[:, :10].any() and not fg[:, -10:].any()


@pytest.mark.parametrize("azimuth", [0.0, 180.0])
def test_landmarks_show_where_visible_and_not_behind_the_head(run, azimuth):
    head = build_layers(run, ["fitted"])
    both = build_layers(run, ["fitted", "landmarks"])
    cam = framing_camera(head, (200, 200), azimuth_deg=azimuth, elevation_deg=0.0)
    base, lit = snapshot(head, cam, supersample=1), snapshot(both, cam, supersample=1)
    X = next(layer for layer in both if layer.name == "landmarks").items[0].P
    px = np.rint(cam.project(X)[0]).astype(int)
    d = X - cam.center
    dist = np.linalg.norm(d, axis=1)
    scene = RayScene(run.fitted.V, run.fitted.F)
    origins = np.broadcast_to(cam.center, X.shape)
    hidden = scene.occluded(origins, d / dist[:, None], 0.0, dist - 10.0)  # > 10 mm behind the skin
    shown = ~scene.occluded(origins, d / dist[:, None], 0.0, dist - 2.0)  # within the snapshot's 2 mm
    colour = rgb("landmarks")
    if azimuth == 0.0:  # (seen from behind, the shown ones are ear points at grazing angles)
        # Where the skin is seen at a grazing angle its depth changes by more than the 2 mm
        # tolerance within one pixel, so only points on skin facing the camera must show.
        # and, as the pixel centre's depth differs from the exact ray's, with 0.5 mm to spare
        # (the medial canthus sits in a crease, 1.85 mm behind the skin its ray grazes)
        facing = scene.cast(origins, d / dist[:, None]).normal @ cam.R[2] < -0.7
        clear = facing & ~scene.occluded(origins, d / dist[:, None], 0.0, dist - 1.5)
        assert np.all(lit[px[clear, 1], px[clear, 0]] == colour)
        assert clear.sum() >= 25  # not vacuous
    far = np.array([np.min(np.linalg.norm(px[~hidden] - p, axis=1), initial=1e9) > 6 for p in px])
    # where a depth edge (an outline over the neck or the background) crosses the pixel, its
    # centre sees another surface than the landmark's exact ray: not a test site
    t_exact = scene.cast(origins, d / dist[:, None]).t
    t_pixel = scene.cast(origins, cam.rays(px.astype(np.float64))).t
    check = hidden & far & (np.abs(t_pixel - t_exact) < 5.0)
    assert np.array_equal(lit[px[check, 1], px[check, 0]], base[px[check, 1], px[check, 0]])
    if azimuth == 0.0:
        assert shown.sum() >= 55  # the face's landmarks face this camera
    else:
        assert check.sum() >= 55  # ... and are hidden by the head from behind
        assert not np.any(np.all(lit[px[check, 1], px[check, 0]] == colour, axis=1))


def test_muscles_add_their_colours(run):
    head = build_layers(run, ["fitted"])
    more = build_layers(run, ["fitted", "muscles", "jaw_axis"])
    cam = front(head, 200)
    a, b = snapshot(head, cam, supersample=1), snapshot(more, cam, supersample=1)
    changed = np.any(a != b, axis=2)
    for name in ("linear_muscle", "sphincter"):
        assert np.all(b == rgb(name), axis=2).sum() > 30
    assert np.all(b[changed] == np.vstack([rgb("linear_muscle"), rgb("sphincter"), rgb("jaw_axis")])[:, None], axis=2).any(axis=0).all()


def test_camera_snapshot_matches_the_rig_mask(run, tmp_path, capsys):
    out = tmp_path / "center.png"
    assert cli_main(["view", str(run.root), "--snapshot", str(out), "--camera", "center", "--layers", "fitted",
                     "--supersample", "1", "--no-legend"]) == 0
    cam = run.camera("center")
    assert capsys.readouterr().out.strip() == f"wrote {out} ({cam.width}x{cam.height} px; layers: fitted)"  # one line, saying what it wrote
    img = read_image(out)
    assert img.shape == (cam.height, cam.width, 3)
    ours = np.any(img != BACKGROUND, axis=2)
    truth = read_mask(run.rig.resolve(run.rig.entry("center").mask))
    iou = (ours & truth).sum() / (ours | truth).sum()
    assert iou > 0.93, iou
    small = tmp_path / "small.png"
    assert cli_main(["-q", "view", str(run.root), "--snapshot", str(small), "--camera", "center", "--size", "256x256",
                     "--layers", "fitted", "--supersample", "1", "--no-legend"]) == 0
    s = np.any(read_image(small) != BACKGROUND, axis=2)
    coarse = truth.reshape(256, 4, 256, 4).mean(axis=(1, 3)) > 0.5
    assert (s & coarse).sum() / (s | coarse).sum() > 0.9


def test_snapshot_carries_its_legend_and_scale_bar(run, tmp_path, capsys):
    bare, keyed = tmp_path / "bare.png", tmp_path / "keyed.png"
    args = ["view", str(run.root), "--camera", "center", "--size", "256x256", "--layers", "fitted,landmarks", "--supersample", "1"]
    assert cli_main(["-q", *args, "--snapshot", str(bare), "--no-legend"]) == 0
    assert cli_main([*args, "--snapshot", str(keyed)]) == 0
    assert capsys.readouterr().out.strip().startswith(f"wrote {keyed} ({256 + PANEL_W}x256 px;")
    a, b = read_image(bare), read_image(keyed)
    assert b.shape == (256, 256 + PANEL_W, 3)  # the render, then the layers' legend
    assert_legend_swatches(b, [rgb("fitted"), rgb("landmarks")])
    changed = np.any(a != b[:, :256], axis=2)
    assert changed.any() and np.flatnonzero(changed.any(axis=1)).min() > 256 - 50  # only the scale bar, at the bottom


def test_view_without_a_display_says_so_in_one_line(run, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert cli_main(["view", str(run.root)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--snapshot" in err and "display" in err


def test_viewer_geometries_are_named_and_grouped(run):
    from workbench.viewer import display_available, draw_list

    items = draw_list(build_layers(run, ["cameras", "landmarks", "textured", "presets"]))
    names = [d["name"] for d in items]
    assert len(set(names)) == len(names) and "landmarks" in names and "textured" in names
    presets = [d for d in items if d["group"] == "presets"]
    assert [d["name"] for d in presets] == [f"preset:{p}" for p in PRESETS] and not any(d["is_visible"] for d in presets)
    tex = next(d for d in items if d["name"] == "textured")["geometry"]
    assert len(tex.triangle_uvs) == 3 * len(run.fitted.F)
    assert not display_available({}, "linux") and display_available({"WAYLAND_DISPLAY": "w"}, "linux") and display_available({}, "darwin")


def test_viewer_opens_with_every_layer_and_the_defaults_shown(run, monkeypatch):
    import open3d as o3d

    from workbench.viewer import show

    seen = {}
    monkeypatch.setattr(o3d.visualization, "draw", lambda geoms, **kw: seen.update(geoms=geoms, **kw))
    show(build_layers(run))
    shown = sorted(d["name"].split(":")[0] for d in seen["geoms"] if d["is_visible"])
    assert set(shown) == {"cameras", "landmarks", "textured"}
    assert {d["name"] for d in seen["geoms"]} >= {"springs", "heatmap", "generic", "jaw_axis"} | {f"preset:{p}" for p in PRESETS}
    assert np.linalg.norm(np.asarray(seen["eye"]) - run.fitted.V.mean(axis=0)) > 300  # outside the head, looking at it


def test_preset_snapshot_poses_the_head(run, tmp_path):
    out = {}
    for preset in PRESETS:
        out[preset] = tmp_path / f"{preset}.png"
        assert cli_main(["view", str(run.root), "--snapshot", str(out[preset]), "--preset", preset, "--layers", "fitted",
                         "--size", "120x120", "--supersample", "1", "--azimuth", "0", "--elevation", "0"]) == 0
    a, b = (read_image(out[p]).astype(int) for p in PRESETS)
    diff = np.abs(a - b).sum(axis=2) > 30
    ys, _ = np.nonzero(diff)
    assert diff.sum() > 40 and ys.mean() > 60  # the jaw opens: changes below the image centre


def test_camera_and_size_need_a_snapshot(run, capsys):
    assert cli_main(["view", str(run.root), "--camera", "center"]) == 2
    assert cli_main(["view", str(run.root), "--snapshot", "x.png", "--size", "12by4"]) == 2
    assert cli_main(["view", str(run.root), "--snapshot", "x.png", "--camera", "nobody"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and "--snapshot" in err[0] and "WxH" in err[1] and "nobody" in err[2]


def test_rays_seen_from_their_own_camera_land_on_the_marked_pixels(run):
    """A camera sees its own rays end-on: each collapses onto the pixel it was marked at."""
    cam = run.camera("center")
    assert cam.dist.size and np.any(cam.dist)
    layers = build_layers(run, ["rays"])
    img = snapshot(layers, cam, supersample=1)
    marks = run.marks
    v = [c.name for c in marks.cameras].index("center")
    uv = marks.observed[v][np.all(np.isfinite(marks.observed[v]), axis=1)]
    px = np.rint(uv).astype(int)
    assert np.all(img[px[:, 1], px[:, 0]] == rgb("rays"))

"""A synthetic rig folder: layout, visible-only landmarks, head masks, detectable targets, determinism."""

import argparse
import json

import cv2
import numpy as np
import pytest

from workbench.errors import InputError
from workbench.io.images import read_gray, read_image, read_mask
from workbench.io.mesh import read_mesh
from workbench.io.yamlfile import read_yaml
from workbench.render import render
from workbench.rig.rigfile import load_rig
from workbench.synth import rig as synth_rig
from workbench.synth.capture import hit_points
from workbench.synth.cli import add_arguments, main
from workbench.synth.rig import SynthOptions, synthesize_rig
from workbench.synth.subject import toy_subject
from workbench.synth.targets import Board

NOISE = 0.5


@pytest.fixture(scope="module")
def rig_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "rig"
    synthesize_rig(out, toy_subject(0), SynthOptions(image_size=448, board_poses=2, noise_px=NOISE))
    return out


def _truth(rig_dir):
    gt = load_rig(rig_dir / "ground_truth" / "rig.yaml")
    return {c.name: gt.camera(c.name) for c in gt.doc.cameras}


def test_layout_and_rig_files(rig_dir):
    rig = load_rig(rig_dir / "rig.yaml")
    names = [c.name for c in rig.doc.cameras]
    assert names == ["right", "center", "left", "heldout"]
    assert [c.role for c in rig.doc.cameras] == ["capture"] * 3 + ["heldout"]
    for c in rig.doc.cameras:
        assert c.K is None and c.R is None and c.t is None and c.dist is None and c.model == "OPENCV"
        assert read_image(rig.resolve(c.image)).shape == (448, 448, 3)
    assert rig.entry("heldout").landmarks is None and rig.entry("heldout").mask is not None
    cams = _truth(rig_dir)
    assert set(cams) == set(names)
    for cam in cams.values():
        assert 0 < np.abs(cam.dist).max() < 0.1  # small, real distortion
        assert 900 < np.linalg.norm(cam.center - synth_rig.head_target(toy_subject(0))) < 1100
    yaws = [np.degrees(np.arctan2(cams[n].center[0], cams[n].center[2])) for n in ("right", "center", "left")]
    assert yaws[0] < -25 and abs(yaws[1]) < 5 and yaws[2] > 25
    gt = rig_dir / "ground_truth"
    for f in ("subject.ply", "landmarks.json", "board_poses.yaml", "synth.yaml"):
        assert (gt / f).is_file()
    V, F = read_mesh(gt / "subject.ply")
    assert np.allclose(V, toy_subject(0).V, atol=1e-4)
    assert not (gt / "subject.obj").exists()  # the toy head has no UVs: vertex colours in the PLY
    assert len(rig.doc.calibration.board.images["center"]) == 2
    assert set(rig.doc.calibration.object.images) == {"right", "center", "left"}
    assert not list(rig_dir.parent.glob(".rig.tmp-*"))


def test_landmark_files_hold_exactly_the_visible_points(rig_dir):
    cams = _truth(rig_dir)
    V, F = read_mesh(rig_dir / "ground_truth" / "subject.ply")
    truth = {k: np.array(v) for k, v in json.loads((rig_dir / "ground_truth" / "landmarks.json").read_text()).items()}
    n_hidden = 0
    for name in ("right", "center", "left"):
        cam = cams[name]
        marked = json.loads((rig_dir / "landmarks" / f"{name}.json").read_text())
        depth = render(V, F, cam, supersample=1).depth
        for k, X in truth.items():
            uv, z = cam.project(X[None])
            u, v = np.round(uv[0]).astype(int)
            # nearest surface along the pixel's ray vs the landmark's own depth (3 x 3 pixels around)
            patch = depth[max(v - 1, 0) : v + 2, max(u - 1, 0) : u + 2]
            if k in marked:
                assert np.linalg.norm(np.array(marked[k]) - uv[0]) < 5 * NOISE
                assert patch.max() > z[0] - 3.0, (name, k)  # not covered: some pixel there sees as deep as the point
            elif cam.in_image(uv, 2.0)[0]:
                n_hidden += 1
                centre = depth[v, u]
                assert centre < z[0] - 2.0 or np.isinf(centre), (name, k)  # something nearer covers it (or a grazing silhouette)
    assert n_hidden > 0  # the side views do hide some jaw points


def test_masks_match_the_head(rig_dir):
    cams = _truth(rig_dir)
    V, F = read_mesh(rig_dir / "ground_truth" / "subject.ply")
    cut = read_yaml(rig_dir / "ground_truth" / "synth.yaml")["neck_cut_y_mm"]
    for name, cam in cams.items():
        mask = read_mask(rig_dir / "masks" / f"{name}.png")
        r = render(V, F, cam, supersample=1)
        with np.errstate(invalid="ignore"):
            expect = r.mask & (hit_points(r, cam)[:, :, 1] >= cut)
        iou = (mask & expect).sum() / (mask | expect).sum()
        assert iou > 0.995
        assert 0.05 < mask.mean() < 0.6
        img = read_image(rig_dir / "images" / f"{name}.png").astype(int)
        bg = np.array(synth_rig.HEAD_BACKGROUND)
        near = cv2.dilate(r.mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)  # anti-aliased rim
        assert np.abs(img[~near] - bg).max() <= 1
        assert (np.abs(img[mask] - bg).sum(axis=1) > 10).mean() > 0.98


def _corners_world(plane_origin, x_axis, y_axis, board):
    P = board.cv().getChessboardCorners()
    return np.asarray(plane_origin) + P[:, :1] * np.asarray(x_axis) + P[:, 1:2] * np.asarray(y_axis)


def test_calibration_targets_detectable_and_where_truth_says(rig_dir):
    rig = load_rig(rig_dir / "rig.yaml")
    cams = _truth(rig_dir)
    obj = rig.doc.calibration.object
    for cam_name, rel in obj.images.items():
        gray = read_gray(rig.resolve(rel))
        for p in obj.planes:
            board = Board(tuple(p.squares), p.square_mm, p.marker_mm, p.first_id)
            corners, ids, _, _ = cv2.aruco.CharucoDetector(board.cv()).detectBoard(gray)
            n = (p.squares[0] - 1) * (p.squares[1] - 1)
            assert ids is not None and len(ids) >= 0.75 * n, (cam_name, p.name)  # 448 px images: small markers
            X = _corners_world(p.origin, p.x_axis, p.y_axis, board)[ids.ravel()]
            uv, _ = cams[cam_name].project(X)
            assert np.median(np.linalg.norm(corners.reshape(-1, 2) - uv, axis=1)) < 0.3
    bd = rig.doc.calibration.board
    board = Board(tuple(bd.squares), bd.square_mm, bd.marker_mm, 0, bd.dictionary)
    poses = read_yaml(rig_dir / "ground_truth" / "board_poses.yaml")["poses"]
    seen_by = [0] * len(poses)
    for cam_name, rels in bd.images.items():
        for k, (rel, pose) in enumerate(zip(rels, poses)):
            corners, ids, _, _ = cv2.aruco.CharucoDetector(board.cv()).detectBoard(read_gray(rig.resolve(rel)))
            if ids is None or len(ids) < 0.75 * (bd.squares[0] - 1) * (bd.squares[1] - 1):
                continue  # a pose placed for another camera (see workbench.synth.targets.board_poses)
            seen_by[k] += 1
            P = board.cv().getChessboardCorners()[ids.ravel()]
            X = P @ np.array(pose["R"]).T + np.array(pose["t"])
            uv, _ = cams[cam_name].project(X)
            assert np.median(np.linalg.norm(corners.reshape(-1, 2) - uv, axis=1)) < 0.3
    # the first pose is shared by every camera; at 448 px the markers of the tilted poses are too small
    # to detect everywhere (the 1024 px sample rig detects them: tests/synth/test_targets.py covers placement)
    assert seen_by[0] >= 2, seen_by


def test_byte_identical_rerun(tmp_path):
    opts = SynthOptions(image_size=160, board_poses=1, noise_px=NOISE, supersample=1, texture_size=64)
    a, b = tmp_path / "a", tmp_path / "b"
    synthesize_rig(a, toy_subject(5), opts)
    synthesize_rig(b, toy_subject(5), opts)
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    assert fa == fb and len(fa) > 10
    for rel in fa:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_failure_leaves_nothing_and_existing_rig_is_kept(tmp_path, monkeypatch):
    out = tmp_path / "rig"

    def boom(*a, **k):
        raise RuntimeError("render failed")

    monkeypatch.setattr(synth_rig, "_write", boom)
    with pytest.raises(RuntimeError):
        synthesize_rig(out, toy_subject(0))
    assert not out.exists() and not list(tmp_path.iterdir())
    out.mkdir()
    (out / "keep.txt").write_text("x")
    with pytest.raises(InputError):
        synthesize_rig(out, toy_subject(0))
    assert (out / "keep.txt").is_file()


def _args(*argv):
    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args([str(a) for a in argv])


def test_cli_rejects_bad_flags(tmp_path):
    with pytest.raises(InputError, match="subject-landmarks"):
        main(_args(tmp_path / "r", "--subject-mesh", tmp_path / "m.obj"))
    with pytest.raises(InputError, match="only valid"):
        main(_args(tmp_path / "r", "--subject-texture", tmp_path / "t.png"))
    with pytest.raises(InputError, match="cameras"):
        main(_args(tmp_path / "r", "--cameras", 0, "--toy"))
    assert not (tmp_path / "r").exists()

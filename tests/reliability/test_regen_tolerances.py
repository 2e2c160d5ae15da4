"""The regeneration comparator accepts last-bit noise and rejects real changes (tests/support/regen.py)."""

from __future__ import annotations

import json

import numpy as np
from tests.support.regen import compare_file, compare_trees

from workbench.io.images import write_png
from workbench.io.mesh import write_ply


def _pair(tmp_path, name, write, a, b):
    (tmp_path / "new").mkdir(exist_ok=True)
    (tmp_path / "ref").mkdir(exist_ok=True)
    write(tmp_path / "new" / name, a)
    write(tmp_path / "ref" / name, b)
    return compare_file(tmp_path / "new" / name, tmp_path / "ref" / name)


def test_images_within_one_level_in_few_pixels_pass_and_more_fail(tmp_path):
    rng = np.random.default_rng(0)
    img = rng.integers(1, 254, (200, 300, 3), dtype=np.uint8)
    few = img.copy()
    few[0, :50, 1] += 1  # 50 of 60000 pixels (0.08 %) one level off: what another CPU does
    assert _pair(tmp_path, "a.png", write_png, few, img) == []
    two = img.copy()
    two[5, 5, 0] += 2
    assert _pair(tmp_path, "b.png", write_png, two, img)
    many = img.copy()
    many[:2, :, 2] += 1  # 600 pixels: 1 %
    assert _pair(tmp_path, "c.png", write_png, many, img)
    assert _pair(tmp_path, "d.png", write_png, img[:, :299].copy(), img)


def test_text_numbers_within_the_tolerance_pass_and_structure_must_match(tmp_path):
    def write(p, doc):
        p.write_text(json.dumps(doc))

    ref = {"K": [[2917.170543183181, 0.0], [0.0, 1.0]], "n": 3, "name": "right"}
    assert _pair(tmp_path, "a.json", write, {**ref, "K": [[2917.170543183182, 0.0], [0.0, 1.0]]}, ref) == []
    assert _pair(tmp_path, "b.json", write, {**ref, "K": [[2917.1715, 0.0], [0.0, 1.0]]}, ref)
    assert _pair(tmp_path, "c.json", write, {**ref, "n": 4}, ref)
    assert _pair(tmp_path, "d.json", write, {**ref, "name": "left"}, ref)
    assert _pair(tmp_path, "e.json", write, {"K": ref["K"], "n": 3}, ref)


def test_ply_vertices_to_the_tolerance_and_faces_exactly(tmp_path):
    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], dtype=np.float64)
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int32)
    C = np.full((4, 3), 128, dtype=np.uint8)

    def write(p, VFC):
        write_ply(p, *VFC)

    assert _pair(tmp_path, "a.ply", write, (V + 1e-6, F, C), (V, F, C)) == []
    assert _pair(tmp_path, "b.ply", write, (V + [0.01, 0, 0], F, C), (V, F, C))
    assert _pair(tmp_path, "c.ply", write, (V, F[:, [0, 2, 1]], C), (V, F, C))
    assert _pair(tmp_path, "d.ply", write, (V, F, C + 5), (V, F, C))


def test_npz_and_file_lists(tmp_path):
    def write(p, arrays):
        np.savez(p, **arrays)

    ref = {"w": np.linspace(0, 1, 5, dtype=np.float32), "ids": np.arange(4, dtype=np.int32)}
    assert _pair(tmp_path, "a.npz", write, {"w": ref["w"] + np.float32(1e-7), "ids": ref["ids"]}, ref) == []
    assert _pair(tmp_path, "b.npz", write, {"w": ref["w"], "ids": ref["ids"][::-1].copy()}, ref)
    (tmp_path / "new" / "extra.txt").write_text("x")
    assert compare_trees(tmp_path / "new", tmp_path / "ref")[0].startswith("file lists differ")

"""Mesh, image and YAML IO: round trips, determinism, one-line errors."""

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.io.images import read_image, read_mask, write_png
from workbench.io.mesh import read_mesh, read_obj, write_obj, write_ply
from workbench.io.yamlfile import read_yaml

V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.5]], float)
F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.int32)


def test_obj_round_trip_with_uvs(tmp_path):
    UV = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0.5]])
    write_obj(tmp_path / "m.obj", V, F, UV, F, material="skin", mtllib="m.mtl")
    V2, F2, UV2, FUV2 = read_obj(tmp_path / "m.obj")
    assert np.allclose(V2, V) and np.array_equal(F2, F) and np.allclose(UV2, UV) and np.array_equal(FUV2, F)
    first = (tmp_path / "m.obj").read_bytes()
    write_obj(tmp_path / "m.obj", V, F, UV, F, material="skin", mtllib="m.mtl")
    assert (tmp_path / "m.obj").read_bytes() == first


def test_ply_round_trip(tmp_path):
    write_ply(tmp_path / "m.ply", V, F, colors=np.full((4, 3), 200))
    V2, F2 = read_mesh(tmp_path / "m.ply")
    assert np.allclose(V2, V) and np.array_equal(F2, F)


def test_quads_are_triangulated(tmp_path):
    (tmp_path / "q.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    _, F2 = read_mesh(tmp_path / "q.obj")
    assert F2.tolist() == [[0, 1, 2], [0, 2, 3]]


@pytest.mark.parametrize(
    "text, field",
    [("v 0 0 0\nv 1 0 0\n", "faces"), ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "faces"),
     ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "vertices"), ("v 0 0 x\n", "line 1")],
)
def test_bad_meshes(tmp_path, text, field):
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(InputError) as e:
        read_mesh(tmp_path / "bad.obj")
    assert f"bad.obj: {field}" in str(e.value)


def test_images(tmp_path):
    img = np.random.default_rng(0).integers(0, 255, (20, 30, 3), dtype=np.uint8)
    write_png(tmp_path / "a.png", img)
    assert np.array_equal(read_image(tmp_path / "a.png", size=(30, 20)), img)
    with pytest.raises(InputError, match="image is 30x20, the rig says 32x20"):
        read_image(tmp_path / "a.png", size=(32, 20), field="cameras[0].image")
    m = np.zeros((5, 6), bool)
    m[1:3, 2:4] = True
    write_png(tmp_path / "m.png", m)
    assert np.array_equal(read_mask(tmp_path / "m.png"), m)
    data = (tmp_path / "a.png").read_bytes()
    (tmp_path / "t.png").write_bytes(data[: len(data) // 3])
    with pytest.raises(InputError, match="truncated"):
        read_image(tmp_path / "t.png")
    with pytest.raises(InputError, match="not found"):
        read_image(tmp_path / "missing.png")


def test_yaml_errors(tmp_path):
    (tmp_path / "b.yaml").write_text("a: [1, 2\n")
    with pytest.raises(InputError, match="not valid YAML"):
        read_yaml(tmp_path / "b.yaml")


OBJ_VARIANTS = {
    "plain": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n",
    "uvs": "mtllib m.mtl\no head\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\ns off\nf 1/1 2/2 3/3\n",
    "comments": "# a comment\nv 0.5 -1e-3 2\nv 1 0 0\n\nv 0 1 0\ng part\nf 3 2 1\n",
    "normals": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",
    "full": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n",
    "negative": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n",
    "quad": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    "tabs": "v\t0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "mixed_uvs": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\nf 1 3 4\n",
    "colours": "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n",
}


@pytest.mark.parametrize("name", sorted(OBJ_VARIANTS))
def test_obj_fast_path_reads_what_the_general_parser_reads(tmp_path, monkeypatch, name):
    """The one-pass NumPy reader of plain triangle OBJs gives the general parser's arrays, and
    every other file (normals, quads, negative indices, tabs, extra columns) goes to the general parser."""
    import workbench.io.mesh as mesh

    (tmp_path / "m.obj").write_text(OBJ_VARIANTS[name])
    fast = read_obj(tmp_path / "m.obj")
    monkeypatch.setattr(mesh, "_plain_triangles", lambda text: None)
    general = read_obj(tmp_path / "m.obj")
    for a, b in zip(fast, general):
        assert (a is None and b is None) or (a.dtype == b.dtype and np.array_equal(a, b))
    monkeypatch.undo()
    assert (mesh._plain_triangles(OBJ_VARIANTS[name]) is not None) == (name in ("plain", "uvs", "comments"))


def _claim_size(path, w, h):
    """Rewrite a PNG's IHDR to claim w x h (CRC kept valid); the pixel data stays."""
    import struct
    import zlib

    data = bytearray(path.read_bytes())
    data[16:24] = struct.pack(">II", w, h)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
    path.write_bytes(bytes(data))


def test_a_png_header_claiming_a_huge_size_is_refused_before_decoding(tmp_path, monkeypatch):
    import cv2

    from workbench.io import images

    write_png(tmp_path / "a.png", np.zeros((20, 30, 3), np.uint8))
    _claim_size(tmp_path / "a.png", 20000, 20000)
    assert images.png_header_size((tmp_path / "a.png").read_bytes()) == (20000, 20000)

    def no_decode(*a, **k):
        raise AssertionError("decoded although the header already rules the file out")

    monkeypatch.setattr(cv2, "imdecode", no_decode)
    for read in (read_image, read_mask):
        with pytest.raises(InputError, match=r"a\.png: cameras\[0\]\.image: image is 20000x20000, the rig says 30x20"):
            read(tmp_path / "a.png", size=(30, 20), field="cameras[0].image")
    _claim_size(tmp_path / "a.png", 40000, 40000)  # no size to compare with: the pixel bound still holds
    with pytest.raises(InputError, match="more than"):
        read_image(tmp_path / "a.png")


def test_a_jpeg_header_is_read_for_its_size_before_decoding(tmp_path, monkeypatch):
    import cv2

    from workbench.io import images

    ok, buf = cv2.imencode(".jpg", np.zeros((20, 30, 3), np.uint8))
    data = bytearray(buf.tobytes())
    assert images.jpeg_header_size(bytes(data)) == (30, 20)
    sof = next(i for i in range(2, len(data) - 1) if data[i] == 0xFF and data[i + 1] in (0xC0, 0xC2))
    data[sof + 5:sof + 9] = (20000).to_bytes(2, "big") + (20000).to_bytes(2, "big")  # height, width
    (tmp_path / "a.jpg").write_bytes(bytes(data))
    assert images.jpeg_header_size(bytes(data)) == (20000, 20000)
    monkeypatch.setattr(cv2, "imdecode", lambda *a, **k: pytest.fail("decoded"))
    with pytest.raises(InputError, match=r"image is 20000x20000, the rig says 30x20"):
        read_image(tmp_path / "a.jpg", size=(30, 20), field="cameras[0].image")
    assert images.jpeg_header_size(b"\xff\xd8\xff\xda\x00\x02") is None and images.jpeg_header_size(b"GIF89a") is None


def test_a_jpeg_turned_by_its_orientation_passes_the_header_check(tmp_path):
    """The header says 30x20; the rig may say 20x30 (EXIF orientation turns it): the decoded size decides."""
    import cv2

    ok, buf = cv2.imencode(".jpg", np.zeros((20, 30, 3), np.uint8))
    (tmp_path / "a.jpg").write_bytes(buf.tobytes())
    with pytest.raises(InputError, match=r"image is 30x20, the rig says 20x30$"):  # no EXIF here: the decoded check
        read_image(tmp_path / "a.jpg", size=(20, 30), field="cameras[0].image")
    assert read_image(tmp_path / "a.jpg", size=(30, 20)).shape == (20, 30, 3)

"""Per-view landmark files: exact round trip, canonical order, and InputError naming file + landmark."""

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.landmarks.io import read_landmarks, read_points3d, write_landmarks
from workbench.landmarks.scheme import NAMES


def test_round_trip_is_exact_ordered_and_byte_stable(tmp_path):
    rng = np.random.default_rng(3)
    names = list(rng.permutation(NAMES)[:30])
    pts = {n: rng.uniform(0, 600, 2) for n in names}
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    write_landmarks(a, pts)
    back = read_landmarks(a, 640, 640)
    assert list(back) == [n for n in NAMES if n in pts]  # canonical order
    for n in names:
        assert np.array_equal(back[n], pts[n])  # bit-exact floats
    write_landmarks(b, dict(reversed(list(pts.items()))))
    assert a.read_bytes() == b.read_bytes()


def test_null_means_absent(tmp_path):
    p = tmp_path / "v.json"
    p.write_text('{"30": [10, 20.5], "31": null}')
    assert list(read_landmarks(p, 100, 100)) == ["30"]


@pytest.mark.parametrize(
    "text, field, words",
    [
        ('{"30": [NaN, 3]}', "30", "finite"),
        ('{"8": [10, Infinity]}', "8", "finite"),
        ('{"12": [99.6, 3]}', "12", "outside"),
        ('{"12": [-0.6, 3]}', "12", "outside"),
        ('{"nose_tip": [1, 2]}', "nose_tip", "unknown"),
        ('{"3": [1, 2, 3]}', "3", "two numbers"),
        ('{"3": ["1", 2]}', "3", "two numbers"),
        ('{"3": [true, 2]}', "3", "two numbers"),
        ('{"3": [1, 2],', "line 1", "JSON"),
        ("[[1, 2]]", "", "object"),
    ],
)
def test_bad_files_name_file_and_field(tmp_path, text, field, words):
    p = tmp_path / "view.json"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        read_landmarks(p, 100, 80)
    assert e.value.source == str(p) and e.value.field == field
    assert words in e.value.message


def test_edge_of_image_is_inside(tmp_path):
    p = tmp_path / "v.json"
    p.write_text('{"0": [-0.5, -0.5], "1": [99.5, 79.5]}')
    assert len(read_landmarks(p, 100, 80)) == 2


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as e:
        read_landmarks(tmp_path / "nope.json")
    assert "nope.json" in str(e.value)


def test_points3d_validation(tmp_path):
    p = tmp_path / "gt.json"
    p.write_text('{"30": [1, 2, 3], "8": [0, 0, 1]}')
    assert list(read_points3d(p)) == ["8", "30"]
    p.write_text('{"30": [1, 2]}')
    with pytest.raises(InputError) as e:
        read_points3d(p)
    assert e.value.field == "30"

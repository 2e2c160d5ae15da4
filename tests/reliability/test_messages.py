"""Error lines name what the user wrote: keys and list indices, not pydantic's validator tags; the
``--set`` item that gave a bad value; why a path is not a file (issue 21 item 9)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from workbench import cli
from workbench.errors import not_a_file

SAMPLE = Path(__file__).resolve().parents[2] / "pipelines" / "sample.yaml"


def _config_error(capfd, *sets: str, pipeline: Path = SAMPLE) -> str:
    capfd.readouterr()
    args = ["config", str(pipeline)]
    for s in sets:
        args += ["--set", s]
    assert cli.main(args) == 2
    lines = capfd.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("item, field, says", [
    ("fit.rbf.smoothing=foo", "fit.rbf.smoothing", "valid number"),
    ("fit.landmarks=[nose, 1]", "fit.landmarks[1]", "valid string"),
    ("fit=3", "fit", "expected a section (a mapping of keys), got 3"),
    ("fit.kernel=cubic", "fit.kernel", "unknown key"),
    ("stages=[landmarks, landmarks]", "stages", "stage 'landmarks' is listed twice"),
])
def test_a_bad_set_value_names_the_set_item_and_the_users_key(capfd, item, field, says):
    line = _config_error(capfd, item)
    assert line.startswith(f"error: --set {item}: {field}: "), line
    assert says in line, line
    for leak in ("constrained-", "list[str]", "instance of", "function-after", "literal["):
        assert leak not in line, line


def test_a_bad_value_in_the_file_still_names_the_file(capfd, tmp_path):
    p = tmp_path / "p.yaml"
    rig = SAMPLE.parents[1] / "sample_rigs" / "synthetic_3cam" / "rig.yaml"
    p.write_text(f"name: t\nrig: {rig}\nstages: [landmarks]\nfit: {{rbf: {{kernel: banana}}}}\n")
    line = _config_error(capfd, "fit.heatmap_png=false", pipeline=p)  # the override of another key is not blamed
    assert line.startswith(f"error: {p}: fit.rbf.kernel: "), line


def test_why_a_path_is_not_a_file(tmp_path):
    os.symlink(tmp_path / "b", tmp_path / "a")
    os.symlink(tmp_path / "a", tmp_path / "b")
    os.symlink(tmp_path / "nowhere", tmp_path / "dangling")
    assert not_a_file(tmp_path) == f"is a folder, not a file: {tmp_path}"
    assert not_a_file(tmp_path / "a").startswith("is a symbolic link that leads to no file")
    assert not_a_file(tmp_path / "dangling").startswith("is a symbolic link that leads to no file")
    assert not_a_file(tmp_path / "missing") == f"file not found: {tmp_path / 'missing'}"


@pytest.mark.parametrize("rig", ["folder", "loop"])
def test_a_rig_that_is_a_folder_or_a_link_loop_says_so(capfd, tmp_path, rig):
    (tmp_path / "folder").mkdir()
    os.symlink(tmp_path / "loop", tmp_path / "loop")
    p = tmp_path / "p.yaml"
    p.write_text(f"name: t\nrig: {rig}\nstages: [landmarks]\n")
    line = _config_error(capfd, pipeline=p)
    assert line.startswith(f"error: {p}: rig: is a ") and ("folder" if rig == "folder" else "symbolic link") in line, line


def test_a_huge_landmark_coordinate_is_printed_short(tmp_path):
    from workbench.errors import InputError
    from workbench.landmarks.io import parse_landmarks

    with pytest.raises(InputError) as e:
        parse_landmarks({"30": [1e300, 10.0]}, tmp_path / "l.json", 64, 48)
    assert "[1e+300, 10.00] lies outside the 64x48 image" in str(e.value) and len(str(e.value)) < 200

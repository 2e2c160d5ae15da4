"""ARKit's 52 shapes: the table, the correctives, linear evaluation, Live Link Face takes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from workbench.commands.animate import head_quaternions
from workbench.errors import InputError
from workbench.expression import arkit
from workbench.expression.livelink import read_take
from workbench.generic.model import default_card_path, load_model

TAKE = Path(__file__).resolve().parents[2] / "examples" / "takes" / "smile_blink_turn.csv"


@pytest.fixture(scope="module")
def generic():
    return load_model(default_card_path())


def test_table_is_arkits_52_in_apples_order_each_citing_facs():
    table = arkit.load_table()
    assert tuple(table) == arkit.NAMES and len(arkit.NAMES) == 52 == len(set(arkit.NAMES))
    assert all(row.facs.startswith(("AU", "no single AU")) for row in table.values())
    assert arkit.NAMES[0] == "eyeBlinkLeft" and arkit.NAMES[17] == "jawOpen" and arkit.NAMES[-1] == "tongueOut"


@pytest.mark.parametrize("edit, field", [
    (lambda rows: rows.pop("cheekPuff"), "shapes"),
    (lambda rows: rows.update({"jawOpen": rows.pop("jawOpen")}), "shapes"),  # out of Apple's order
    (lambda rows: rows["jawOpen"].update({"jaw_degs": 3}), "shapes.jawOpen"),
    (lambda rows: rows["mouthClose"]["close"].update({"shape": "nope"}), "shapes.mouthClose.close.shape"),
])
def test_a_bad_table_is_one_clear_error(tmp_path, edit, field):
    doc = yaml.safe_load(arkit.default_table_path().read_text())
    edit(doc["shapes"])
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(InputError) as e:
        arkit.load_table(path)
    assert e.value.field.startswith(field) and str(path) in str(e.value)


def test_eye_turn_is_rigid_and_turns_the_gaze(generic):
    skin = np.ones(len(generic.V))
    N = np.zeros_like(generic.V)
    d = arkit.corrective(generic, arkit.Shape(facs="AU61", eye={"side": "l", "yaw_deg": 20}), skin, N)
    moved = np.flatnonzero(np.linalg.norm(d, axis=1) > 1e-9)
    eyes = np.asarray(generic.regions["eyeballs"])
    assert set(moved) <= set(eyes) and np.all(generic.V[moved, 0] > 0)  # the left eyeball only
    X = generic.V[moved] + d[moved]
    i, j = moved[:50], moved[50:100]
    np.testing.assert_allclose(np.linalg.norm(X[:50] - X[50:100], axis=1), np.linalg.norm(generic.V[i] - generic.V[j], axis=1), atol=1e-9)
    front = moved[np.argmax(generic.V[moved, 2])]  # the pupil's front turns towards +x by the angle
    c = generic.V[moved].mean(axis=0)
    a, b = generic.V[front] - c, generic.V[front] + d[front] - c
    assert np.degrees(np.arctan2(b[0], b[2]) - np.arctan2(a[0], a[2])) == pytest.approx(20.0, abs=0.5)


def test_jaw_yaw_takes_the_chin_sideways_and_leaves_the_skull(generic):
    d = arkit._jaw_yaw(generic, arkit.head_frame(generic), 4.0)
    chin = generic.landmarks["8"]
    assert d[chin, 0] > 3.0 and abs(d[chin, 1]) < 0.05  # sideways in the head frame (its y is tilted a little)
    w = np.asarray(generic.jaw_weights)
    assert np.all(np.linalg.norm(d[w == 0], axis=1) == 0)


def test_side_fade_keeps_one_side():
    class M:
        V = np.array([[-40.0, 0, 0], [-3.0, 0, 0], [0.0, 0, 0], [40.0, 0, 0]] + [[0, 0, 0]] * 5)
        landmarks = {"36": 4, "45": 5, "8": 6, "19": 7, "24": 8}
    M.V[4], M.V[5], M.V[6], M.V[7], M.V[8] = [-30, 0, 0], [30, 0, 0], [0, -60, 0], [-10, 20, 0], [10, 20, 0]
    w = arkit.side_fade(M, +1)
    assert w[0] == 0 and w[3] == 1 and 0 < w[1] < w[2] < 1 and arkit.side_of("mouthLeft") == 0 and arkit.side_of("eyeBlinkRight") == -1


def test_evaluate_is_the_weighted_sum():
    rng = np.random.default_rng(1)
    V, D = rng.normal(size=(30, 3)), rng.normal(size=(52, 30, 3))
    D[rng.random(D.shape) < 0.7] = 0
    bs = arkit.Blendshapes(arkit.NAMES, V, D)
    w = rng.random(52)
    np.testing.assert_allclose(bs.evaluate(w), V + np.einsum("k,kij->ij", w, D), atol=1e-12)


def test_the_example_take_reads_at_60_fps_with_the_head_turn():
    take = read_take(TAKE)
    assert take.fps == 60 and take.weights.shape == (120, 52) and take.head.shape == (120, 3)
    np.testing.assert_allclose(take.times, np.arange(120) / 60, atol=1e-9)
    assert take.weights[:, arkit.NAMES.index("jawOpen")].max() == pytest.approx(0.8, abs=0.01)


def _take(tmp_path, edit) -> Path:
    lines = TAKE.read_text().splitlines()
    edit(lines)
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("edit, field", [
    (lambda L: L.__setitem__(0, L[0].replace(",JawOpen,", ",JawOpenX,")), "columns"),
    (lambda L: L.__setitem__(5, L[5].replace("0.000000", "nan", 1)), "row 6: "),
    (lambda L: L.__setitem__(5, L[5].replace("0.000000", "abc", 1)), "row 6: "),
    (lambda L: L.__setitem__(9, L[3]), "row 10: Timecode"),
    (lambda L: L.__setitem__(2, "12:00:00:xx.000" + L[2][15:]), "row 3: Timecode"),
    (lambda L: L.__delitem__(slice(1, None)), "rows"),
])
def test_a_bad_take_is_one_clear_error(tmp_path, edit, field):
    with pytest.raises(InputError) as e:
        read_take(_take(tmp_path, edit))
    assert e.value.field.startswith(field), e.value.field


def test_head_quaternions_turn_about_the_named_axes():
    q = head_quaternions(np.array([[np.pi / 2, 0, 0], [0, np.pi / 2, 0], [0, 0, np.pi / 2], [0, 0, 0]]))
    s = np.sqrt(0.5)
    np.testing.assert_allclose(q, [[0, s, 0, s], [s, 0, 0, s], [0, 0, s, s], [0, 0, 0, 1]], atol=1e-12)

"""The generic model card: round trip, validation errors that name card and field, warp."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from workbench.errors import InputError
from workbench.generic.model import LinearMuscle, SheetMuscle, Sphincter, default_card_path, load_model, save_model

MUSCLE_BASES = ("zygomatic_major", "levator_labii_superioris", "depressor_anguli_oris", "frontalis_inner",
                "frontalis_outer", "corrugator", "risorius", "mentalis")


def test_default_card_loads_with_the_contract_fields(generic_model):
    nV = len(generic_model.V)
    assert 10_000 <= nV <= 40_000
    assert generic_model.F.dtype == np.int32 and generic_model.F.max() < nV
    assert generic_model.FUV.shape == generic_model.F.shape and generic_model.UV.shape[1] == 2
    assert np.all((generic_model.UV >= 0) & (generic_model.UV <= 1))
    assert generic_model.jaw_weights.shape == (nV,) and generic_model.jaw_axis.shape == (2, 3)
    for r in ("skull", "eyeballs", "mouth_cavity", "face"):
        assert len(generic_model.regions[r]) > 0
    names = {m.name for m in generic_model.muscles}
    for base in MUSCLE_BASES:
        assert {f"{base}_l", f"{base}_r"} <= names
    assert {"orbicularis_oris", "orbicularis_oculi_l", "orbicularis_oculi_r"} <= names
    assert len(generic_model.landmarks) == 74


def test_round_trip_is_exact_and_byte_stable(generic_model, tmp_path):
    card = tmp_path / "copy" / "head.yaml"
    save_model(generic_model, card)
    back = load_model(card)
    for attr in ("V", "F", "UV", "FUV", "jaw_weights", "jaw_axis"):
        np.testing.assert_array_equal(getattr(back, attr), getattr(generic_model, attr), err_msg=attr)
    assert back.landmarks == generic_model.landmarks
    assert set(back.regions) == set(generic_model.regions)
    for k in generic_model.regions:
        np.testing.assert_array_equal(back.regions[k], generic_model.regions[k])
    for a, b in zip(generic_model.muscles, back.muscles):
        assert type(a) is type(b) and a.name == b.name
        if isinstance(a, (LinearMuscle, SheetMuscle)):
            np.testing.assert_allclose(a.attachment, b.attachment, atol=1e-5)
            assert abs(a.rf_mm - b.rf_mm) < 1e-5
        if isinstance(a, SheetMuscle):
            np.testing.assert_allclose(a.width_axis, b.width_axis, atol=1e-5)
            assert abs(a.width_mm - b.width_mm) < 1e-5 and abs(a.depth_mm - b.depth_mm) < 1e-5
        elif isinstance(a, Sphincter):
            np.testing.assert_allclose(a.axes, b.axes, atol=1e-5)
    card2 = tmp_path / "again" / "head.yaml"
    save_model(back, card2)
    for suffix in (".yaml", ".ply", ".npz"):
        assert card.with_suffix(suffix).read_bytes() == card2.with_suffix(suffix).read_bytes(), suffix


def test_muscles_come_in_mirrored_pairs(generic_model):
    by_name = {m.name: m for m in generic_model.muscles}
    flip = np.array([-1.0, 1.0, 1.0])
    for name, m in by_name.items():
        r = by_name.get(name[:-2] + "_r")
        if name.endswith("_l") and isinstance(m, SheetMuscle):
            np.testing.assert_allclose(m.attachment, r.attachment * flip, atol=1e-5)
            np.testing.assert_allclose(m.width_axis, r.width_axis * flip, atol=1e-5)
        elif name.endswith("_l") and isinstance(m, Sphincter):
            assert m.center[0] > 0
            np.testing.assert_allclose(m.center, r.center * flip, atol=1.0)
            np.testing.assert_allclose(m.semi_axes_mm, r.semi_axes_mm, atol=0.5)
        elif name.endswith("_l"):
            assert m.attachment[0] > 0 and r.attachment[0] < 0
            np.testing.assert_allclose(m.attachment, r.attachment * flip, atol=1.0)
            np.testing.assert_allclose(m.insertion, r.insertion * flip, atol=1.0)
            assert 0 <= m.rs_mm < m.rf_mm


def _bad_card(tmp_path: Path, edit) -> Path:
    src = default_card_path()
    dst = tmp_path / "bad"
    dst.mkdir()
    for suffix in (".ply", ".npz"):
        shutil.copy(src.with_suffix(suffix), dst / src.with_suffix(suffix).name)
    card = yaml.safe_load(src.read_text())
    edit(card)
    path = dst / src.name
    path.write_text(yaml.safe_dump(card, sort_keys=False))
    return path


def _set_muscle(name, key, value):
    def edit(card):
        for m in card["muscles"]:
            if m["name"] == name:
                m[key] = value
    return edit


@pytest.mark.parametrize("edit, field", [
    (lambda c: c["landmarks"].__setitem__("30", 10**7), "landmarks.30"),
    (lambda c: c["landmarks"].__setitem__("nose_tipp", 3), "landmarks.nose_tipp"),
    (lambda c: c.__setitem__("jaw_axis", [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]), "jaw_axis"),
    (_set_muscle("risorius_l", "rs_mm", 500.0), "muscles.risorius_l.rs_mm"),
    (_set_muscle("mentalis_r", "zone_deg", -5.0), "muscles.mentalis_r.zone_deg"),
    (_set_muscle("orbicularis_oris", "axes", [[1, 0, 0], [1, 0, 0], [0, 0, 1]]), "muscles.orbicularis_oris.axes"),
    (_set_muscle("orbicularis_oculi_l", "semi_axes_mm", [10.0, 0.0]), "muscles.orbicularis_oculi_l.semi_axes_mm"),
    (lambda c: c.__setitem__("muscles", [m for m in c["muscles"] if m["name"] != "corrugator_r"]), "muscles.corrugator_l"),
    (lambda c: c.__setitem__("mesh", "missing.ply"), "mesh"),
    (lambda c: c.__setitem__("mesh_units", "inch"), "mesh_units"),
    (lambda c: c.__setitem__("colour", "red"), "colour"),
])
def test_bad_cards_name_card_and_field(tmp_path, edit, field):
    card = _bad_card(tmp_path, edit)
    with pytest.raises(InputError) as e:
        load_model(card)
    assert e.value.source == str(card)
    assert e.value.field == field, str(e.value)


def test_bad_arrays_are_reported(tmp_path):
    card = _bad_card(tmp_path, lambda c: None)
    npz = card.with_suffix(".npz")
    with np.load(npz) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["jaw_weights"] = arrays["jaw_weights"] * 2.0
    np.savez(npz, **arrays)
    with pytest.raises(InputError, match="jaw_weights"):
        load_model(card)
    arrays["jaw_weights"] = arrays["jaw_weights"] / 2.0
    del arrays["region_skull"]
    np.savez(npz, **arrays)
    with pytest.raises(InputError, match="region_skull"):
        load_model(card)


def test_warp_moves_every_geometric_part(generic_model):
    A = np.diag([1.1, 0.9, 1.0])
    t = np.array([5.0, -3.0, 2.0])
    w = generic_model.warp(lambda P: P @ A.T + t)
    np.testing.assert_allclose(w.V, generic_model.V @ A.T + t)
    np.testing.assert_allclose(w.jaw_axis, generic_model.jaw_axis @ A.T + t)
    for a, b in zip(generic_model.muscles, w.muscles):
        if isinstance(a, LinearMuscle):
            np.testing.assert_allclose(b.attachment, A @ a.attachment + t)
            s = np.linalg.norm(b.insertion - b.attachment) / np.linalg.norm(a.insertion - a.attachment)
            assert b.rf_mm == pytest.approx(a.rf_mm * s)
        elif isinstance(a, SheetMuscle):
            np.testing.assert_allclose(b.attachment, A @ a.attachment + t)
            np.testing.assert_allclose(b.insertion, A @ a.insertion + t)
            assert abs(b.width_axis @ (b.attachment - b.insertion)) < 1e-9 and np.linalg.norm(b.width_axis) == pytest.approx(1.0)
            u = (b.attachment - b.insertion) / np.linalg.norm(b.attachment - b.insertion)
            e = A @ (0.5 * a.width_mm * a.width_axis)
            assert b.width_mm == pytest.approx(2 * np.linalg.norm(e - (e @ u) * u))
        else:
            assert isinstance(b, Sphincter)
            np.testing.assert_allclose(b.center, A @ a.center + t)
            np.testing.assert_allclose(b.axes @ b.axes.T, np.eye(3), atol=1e-9)
            np.testing.assert_allclose(b.semi_axes_mm[0], np.linalg.norm(A @ a.axes[0]) * a.semi_axes_mm[0], rtol=1e-9)
    assert w.landmarks == generic_model.landmarks and w.F is generic_model.F

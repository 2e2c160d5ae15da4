"""``rig.yaml`` as text a person can read: every key with a comment saying what it means.

The document is a plain dict in the :class:`~workbench.rig.rigfile.RigFile` schema; the text
parses back to the same dict (:func:`rig_text` checks this). Keys repeated per camera or per
plate are explained on the first entry only. Long lists of calibration shots are flow lists
wrapped at :data:`WIDTH` characters.
"""

from __future__ import annotations

import yaml

WIDTH = 120
"""Wrap width of the calibration shot lists."""
COMMENT_COLUMN = 40
"""Column at which a key's comment starts (later when the key and value are longer)."""

HEADER = (
    "# rig.yaml: the cameras of one capture and their calibration shots.\n"
    "# Paths are relative to this file's folder. The schema: workbench/rig/rigfile.py; the README's \"Your own capture\".\n"
)

CAMERA_NOTES = {
    "name": "camera name: the capture's file name without extension",
    "width": "image width, px (read from the file)",
    "height": "image height, px",
    "model": "lens model (COLMAP's): OPENCV = pinhole + k1 k2 p1 p2; PINHOLE = no distortion",
    "role": "capture (used by the pipeline) or heldout (evaluation only)",
    "image": "the capture; every camera's is taken at the same instant",
    "mask": "optional head mask, white = head (the fit's silhouette rounds use it)",
    "landmarks": "optional landmarks {name: [x, y]} px: iBUG-68 numbers \"0\"..\"67\" and ear names",
}
PLANE_NOTES = {
    "name": "plate name (its print file is object_<name>.pdf)",
    "squares": "squares along the plate's x and y",
    "square_mm": "square side, mm (check your print with a ruler)",
    "marker_mm": "marker side, mm",
    "first_id": "id of the plate's first ArUco marker (the plates' ids never overlap)",
    "origin": "world mm of the printed squares' top-left corner",
    "x_axis": "world direction along the printed rows",
    "y_axis": "world direction down the printed columns",
}
BOARD_NOTES = {
    "type": "charuco (markers: every view agrees on the corner ids) or chessboard",
    "dictionary": "ArUco dictionary of the board's markers",
    "squares": "squares along the board's x and y",
    "square_mm": "square side, mm (check your print with a ruler)",
    "marker_mm": "marker side, mm",
    "images": "camera -> its shots; entry k is pose k, the same instant in every camera",
}


def rig_text(doc: dict, camera_hints: dict[str, list[str]] | None = None) -> str:
    """The rig document as commented YAML.

    Parameters
    ----------
    doc : a rig document (``units``, ``cameras``, ``calibration``), plain dict.
    camera_hints : camera name -> extra comment lines written under that camera (e.g. EXIF).

    Returns
    -------
    The text; ``yaml.safe_load`` of it equals ``doc``.
    """
    hints = camera_hints or {}
    out = [HEADER.rstrip("\n")]
    out.append(_line(0, "units", doc.get("units", "mm"), "lengths in this file are millimetres"))
    out.append(_line(0, "cameras", None, "one entry per camera; the keys are explained on the first"))
    for k, cam in enumerate(doc["cameras"]):
        for j, (key, value) in enumerate(cam.items()):
            note = CAMERA_NOTES.get(key, "") if k == 0 else ""
            out.append(_line(4, key, value, note, dash=j == 0))
        out += [f"    # {h}" for h in hints.get(cam["name"], [])]
        if k == 0:
            out.append("    # (no K, dist, R, t: the calibrate stage measures them and writes them into the run's rig.yaml)")
    cal = doc.get("calibration") or {}
    if cal:
        out.append(_line(0, "calibration", None, "the calibration shots and the targets they show (workbench targets)"))
    if "object" in cal:
        out += _object_lines(cal["object"])
    if "board" in cal:
        out += _board_lines(cal["board"])
    if doc.get("ground_truth") is not None:
        out.append(_line(0, "ground_truth", doc["ground_truth"], "folder of true values (synthetic rigs only)"))
    text = "\n".join(out) + "\n"
    if yaml.safe_load(text) != doc:
        raise AssertionError("rig_text does not round-trip")  # a bug here, never bad input
    return text


def _object_lines(obj: dict) -> list[str]:
    out = [_line(2, "object", None, "the two-plate object: seen by every camera at once; defines the world frame")]
    out.append(_line(4, "dictionary", obj["dictionary"], "ArUco dictionary of the plates' markers"))
    out.append(_line(4, "planes", None, "world frame: origin mid-ridge, x along the ridge, y up, z towards the cameras"))
    for k, plane in enumerate(obj["planes"]):
        for j, (key, value) in enumerate(plane.items()):
            out.append(_line(8, key, value, PLANE_NOTES.get(key, "") if k == 0 else "", dash=j == 0))
    out.append(_line(4, "images", None if obj["images"] else {}, "camera -> its shot of the object (one per camera, same instant)"))
    for cam, rel in obj["images"].items():
        out.append(_line(6, cam, rel))
    return out


def _board_lines(board: dict) -> list[str]:
    out = [_line(2, "board", None, "the planar ChArUco board, shown to all cameras at once in many poses")]
    for key, value in board.items():
        if key == "images":
            out.append(_line(4, "images", None if value else {}, BOARD_NOTES["images"]))
            for cam, rels in value.items():
                out.append(_wrapped(6, cam, rels))
        else:
            out.append(_line(4, key, value, BOARD_NOTES.get(key, "")))
    return out


def yaml_scalar(value) -> str:
    """One value in YAML flow style (``[7, 5]``, ``30.0``, ``images/left.png``)."""
    return yaml.safe_dump([value], default_flow_style=True, width=10**6).strip()[1:-1]


def _line(indent: int, key: str, value, note: str = "", dash: bool = False) -> str:
    """``key: value  # note`` at ``indent`` spaces (a sequence entry's first key gets ``- ``)."""
    lead = " " * (indent - 2) + "- " if dash else " " * indent
    text = f"{lead}{key}:" + ("" if value is None else f" {yaml_scalar(value)}")
    if not note:
        return text
    return f"{text.ljust(COMMENT_COLUMN - 1)} # {note}" if len(text) < COMMENT_COLUMN - 1 else f"{text}  # {note}"


def _wrapped(indent: int, key: str, items: list[str]) -> str:
    """``key: [a, b, ...]`` as a flow list wrapped at :data:`WIDTH`, continuation lines indented deeper."""
    lines, cur = [], " " * indent + f"{key}: ["
    for i, item in enumerate(items):
        piece = yaml_scalar(item) + (", " if i < len(items) - 1 else "]")
        if len(cur) + len(piece.rstrip()) > WIDTH and not cur.endswith("["):
            lines.append(cur.rstrip())
            cur = " " * (indent + 2)
        cur += piece
    if not items:
        cur += "]"
    lines.append(cur)
    return "\n".join(lines)

"""The bad-input corpus (``tests/reliability/bad_inputs/cases.yaml``): every malformed input stops the run
with exit code 2, exactly one stderr line naming the file and the field, no traceback, and the
run folder byte-for-byte as it was before (absent, or holding a valid earlier run); a case
with ``out`` runs into that folder instead of ``runs/<pipeline>`` and keeps the whole project as it was.

Each case is data: corruptions applied to a copy of a small valid project (see
``tests/reliability/project.py``) by :func:`corrupt`; most run ``workbench.cli.main`` in-process (fast),
the ones marked ``via: subprocess`` run ``python -m workbench`` for real.
"""

from __future__ import annotations

import json
import shutil
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from tests.reliability.project import make_project, run_cli, tree_hashes
from workbench import cli

CASES = yaml.safe_load((Path(__file__).parent / "bad_inputs" / "cases.yaml").read_text())


def test_the_corpus_is_large_and_well_formed():
    ids = [c["id"] for c in CASES]
    assert len(ids) >= 110 and len(set(ids)) == len(ids)  # the README's promise
    kinds = {i.split("_")[0] for i in ids}
    assert {"rig", "landmarks", "card", "pipeline"} <= kinds
    assert sum(c.get("via") == "subprocess" for c in CASES) >= 5
    assert sum(bool(c.get("prepopulated")) for c in CASES) >= 5
    for c in CASES:
        assert set(c) <= {"id", "pipeline", "set", "prepopulated", "via", "out", "corrupt", "expect"}, c["id"]
        assert set(c["expect"]) == {"file", "field"}, c["id"]


# ---------------------------------------------------------------------------- corruptions
def _walk(doc, dotted: str):
    """(container, key) of a dotted path; a part indexes a list as a number, a mapping as a string."""
    parts = dotted.split(".")
    node = doc
    for p in parts[:-1]:
        node = node[int(p) if isinstance(node, list) else p]
    last = parts[-1]
    return node, int(last) if isinstance(node, list) else last


def corrupt(root: Path, op: dict) -> None:
    """Apply one corruption operation (see the header of cases.yaml) below ``root``."""
    ((kind, arg),) = op.items()
    path = root / (arg if isinstance(arg, str) else arg["file"])
    if kind == "delete":
        path.unlink()
    elif kind == "copy":
        shutil.copyfile(root / arg["from"], path)
    elif kind == "truncate":
        path.write_bytes(path.read_bytes()[: arg["keep"]])
    elif kind == "write":
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(arg["text"])
    elif kind in ("yaml_set", "yaml_del"):
        doc = yaml.safe_load(path.read_text())
        node, last = _walk(doc, arg["key"])
        if kind == "yaml_set":
            node[last] = arg["value"]
        else:
            del node[last]
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
    elif kind == "json_set":
        doc = json.loads(path.read_text())
        doc[arg["key"]] = arg["value"]
        path.write_text(json.dumps(doc))  # NaN is written as the (non-standard) literal NaN
    elif kind == "resize_image":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(path), cv2.resize(img, tuple(arg["size"]), interpolation=cv2.INTER_NEAREST))
    elif kind == "landmarks_on_line":
        doc = json.loads(path.read_text())
        names = list(doc)
        for i, n in enumerate(names):
            s = 20.0 + 300.0 * i / max(1, len(names) - 1)
            doc[n] = [s, s]
        path.write_text(json.dumps(doc))
    elif kind == "fill_image":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(path), np.full_like(img, arg["value"]))
    elif kind == "remap_image":  # pixel values mapped ({from: to}), the others kept
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        out = img.copy()
        for a, b in arg["values"].items():
            out[img == int(a)] = int(b)
        cv2.imwrite(str(path), out)
    elif kind == "blur_image":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(path), cv2.GaussianBlur(img, (arg["ksize"], arg["ksize"]), 0))
    elif kind == "to_16bit":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(path), img.astype(np.uint16) * 257)
    elif kind == "to_grey":
        cv2.imwrite(str(path), cv2.imread(str(path), cv2.IMREAD_GRAYSCALE))
    elif kind == "convert_image":  # written to another file (its extension chooses the format), optionally resized
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if "size" in arg:
            img = cv2.resize(img, tuple(arg["size"]), interpolation=cv2.INTER_AREA)
        cv2.imwrite(str(root / arg["to"]), img)
    elif kind == "mkdir":
        path.mkdir(parents=True)
    elif kind == "png_header_size":  # the IHDR chunk claims another size (its CRC kept valid), the pixels stay
        data = bytearray(path.read_bytes())
        assert data[12:16] == b"IHDR", path
        data[16:24] = struct.pack(">II", *arg["size"])
        data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
        path.write_bytes(bytes(data))
    elif kind == "npz_del":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files if k != arg["key"]}
        np.savez(path, **arrays)
    elif kind == "npz_scale":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        arrays[arg["key"]] = arrays[arg["key"]] * arg["factor"]
        np.savez(path, **arrays)
    else:
        raise AssertionError(f"unknown corruption {kind!r}")


# ---------------------------------------------------------------------------- the project
@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """A valid project whose runs/<pipeline>/ hold valid runs, made at the path the cases use."""
    base = tmp_path_factory.mktemp("bad-inputs")
    work = make_project(base / "project")
    for name in ("fast", "cal"):
        assert cli.main(["-q", "run", str(work / f"{name}.yaml"), "--out", str(work / "runs" / name)]) == 0
    shutil.move(str(work), str(base / "pristine"))
    return base


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_bad_input(case, pristine, capfd):
    work = pristine / "project"
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(pristine / "pristine", work, symlinks=True)
    name = case["pipeline"]
    run_dir = work / case.get("out", f"runs/{name}")
    watched = work if "out" in case else work / "runs"  # an --out elsewhere: nothing in the project may change
    if not case.get("prepopulated"):
        shutil.rmtree(work / "runs")
    for op in case["corrupt"]:
        corrupt(work, op)
    before = tree_hashes(watched)
    args = ["-q", "run", str(work / f"{name}.yaml"), "--out", str(run_dir)]
    for s in case.get("set", []):
        args += ["--set", s]
    if case.get("via") == "subprocess":
        proc = run_cli(args, cwd=work)
        code, err = proc.returncode, proc.stderr
    else:
        capfd.readouterr()
        code = cli.main(args)
        err = capfd.readouterr().err
    lines = err.splitlines()
    assert "Traceback" not in err, err
    assert code == 2, err
    assert len(lines) == 1, err
    named = case["expect"]["file"]
    where = f"{named if named.startswith('--set ') else work / named}: "  # a --set item, or a project file
    assert lines[0].startswith(f"error: {where}"), (lines[0], where)
    field = case["expect"]["field"]
    if field:
        assert lines[0].startswith(f"error: {where}{field}: "), (lines[0], field)
    assert tree_hashes(watched) == before, "the run folder changed"


def test_a_failure_after_a_stage_was_redone_restores_the_whole_run_folder(tmp_path):
    """Stage alpha is redone (its config changed), then beta fails: alpha's old folder, config.yaml
    and metrics.json come back byte-for-byte, and no temporary folder is left."""
    import types

    from pydantic import Field

    from workbench.config import StageConfig, load_pipeline
    from workbench.errors import InputError
    from workbench.pipeline import run_pipeline

    def stage(name, fail=False):
        mod = types.ModuleType(name)

        class Config(StageConfig):
            gain: float = Field(1.0, description="a gain")

        def run(ctx, cfg):
            (ctx.out / "v.txt").write_text(f"{cfg.gain}\n")
            if fail and cfg.gain > 1:
                raise InputError("beta.yaml", "gain", "too high")
            return {"gain": cfg.gain}

        mod.NAME, mod.NEEDS, mod.Config, mod.run = name, (), Config, run
        return mod

    reg = (stage("alpha"), stage("beta", fail=True))
    (tmp_path / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    (tmp_path / "p.yaml").write_text("name: t\nrig: rig.yaml\ngeneric: card.yaml\nstages: [alpha, beta]\n")
    out = tmp_path / "runs" / "t"
    run_pipeline(load_pipeline(tmp_path / "p.yaml", reg), reg, out)
    before = tree_hashes(out)
    with pytest.raises(InputError):
        run_pipeline(load_pipeline(tmp_path / "p.yaml", reg, ["alpha.gain=3", "beta.gain=2"]), reg, out)
    assert tree_hashes(out) == before

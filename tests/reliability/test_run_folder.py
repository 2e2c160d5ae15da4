"""Run folders are owned and locked (workbench/run_claim.py); a finished stage whose files changed is redone.

Most tests run two tiny stages in-process; the lock tests use real second processes (a holder
started with ``python -c``, killed with SIGKILL, and ``python -m workbench run`` on the toy project).
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import signal
import subprocess
import sys
import types
from pathlib import Path

import pytest
from pydantic import Field

from tests.reliability.project import GENERIC, env, run_cli, tree_hashes
from workbench import cli
from workbench.config import StageConfig, load_pipeline
from workbench.errors import InputError
from workbench.pipeline import run_pipeline
from workbench.run_claim import LOCK, MARKER, RunLayout, claimed_run_folder

CALLS: list[str] = []
GENERIC_CARD = GENERIC / "generic_head.yaml"


def _stage(name: str, fail: bool = False) -> types.ModuleType:
    mod = types.ModuleType(f"stage_{name}")

    class Config(StageConfig):
        gain: float = Field(1.0, description="a gain")

    def run(ctx, cfg):
        CALLS.append(name)
        (ctx.out / "value.txt").write_text(f"{cfg.gain}\n")
        (ctx.out / "sub").mkdir()
        (ctx.out / "sub" / "more.txt").write_text("more\n")
        if fail and cfg.gain > 1:
            raise InputError("stage", name, "synthetic failure")
        return {"gain": cfg.gain}

    mod.NAME, mod.NEEDS, mod.Config, mod.run = name, (), Config, run
    return mod


REG = (_stage("alpha"), _stage("beta", fail=True))


@pytest.fixture
def project(tmp_path, monkeypatch):
    (tmp_path / "rig").mkdir()
    (tmp_path / "rig" / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "rig" / "report").mkdir()
    (tmp_path / "rig" / "report" / "mask.png").write_bytes(b"the user's mask")
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    (tmp_path / "p.yaml").write_text("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha, beta]\n")
    monkeypatch.setattr(cli, "registry", lambda: REG)
    CALLS.clear()
    return tmp_path


def _run(project: Path, out: Path, *sets: str) -> dict:
    return run_pipeline(load_pipeline(project / "p.yaml", REG, list(sets)), REG, out)


def _cli(project: Path, out: Path, capfd) -> tuple[int, list[str]]:
    capfd.readouterr()
    code = cli.main(["-q", "run", str(project / "p.yaml"), "--out", str(out)])
    return code, capfd.readouterr().err.splitlines()


# ---------------------------------------------------------------------------- ownership
def test_a_new_run_folder_is_marked_and_left_unlocked(project):
    out = project / "runs" / "t"
    _run(project, out)
    assert (out / MARKER).read_text().startswith("workbench ")
    assert not (out / LOCK).exists()
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "alpha", "beta", "config.yaml", "metrics.json"]


@pytest.mark.parametrize("where", ["rig", "rig/report", ".", "card-folder"])
def test_the_rig_folder_and_folders_holding_inputs_are_refused(project, capfd, where):
    if where == "card-folder":  # the generic card in a folder of its own
        (project / "cards").mkdir()
        (project / "card.yaml").rename(project / "cards" / "card.yaml")
        (project / "p.yaml").write_text((project / "p.yaml").read_text().replace("card.yaml", "cards/card.yaml"))
        where = "cards"
    before = tree_hashes(project)
    code, lines = _cli(project, project / where, capfd)
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {project / where}: "), lines
    assert tree_hashes(project) == before


def test_a_new_run_folder_inside_the_rig_folder_is_fine(project):
    _run(project, project / "rig" / "runs" / "t")
    assert (project / "rig" / "runs" / "t" / "beta" / "value.txt").is_file()
    assert (project / "rig" / "report" / "mask.png").read_bytes() == b"the user's mask"


def test_a_folder_with_the_users_files_is_refused_and_untouched(project, capfd):
    out = project / "mine"
    for rel, text in {"notes.txt": "n", "export/my_scene.blend": "s", "alpha/keep.txt": "k", "metrics.json": "{}"}.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_text(text)
    before = tree_hashes(out)
    code, lines = _cli(project, out, capfd)
    assert code == 2 and len(lines) == 1 and "not a workbench run folder" in lines[0] and "notes.txt" in lines[0]
    assert tree_hashes(out) == before and CALLS == []


def test_a_users_file_at_the_root_of_a_run_folder_is_kept(project):
    """The workbench replaces only its own root files and stage folders in a marked folder."""
    out = project / "runs" / "t"
    _run(project, out)
    (out / "notes.txt").write_text("mine\n")
    _run(project, out, "alpha.gain=2")
    assert (out / "notes.txt").read_text() == "mine\n" and (out / "alpha" / "value.txt").read_text() == "2.0\n"


def test_an_empty_folder_is_claimed(project):
    (project / "empty").mkdir()
    _run(project, project / "empty")
    assert (project / "empty" / MARKER).is_file()


def test_a_run_folder_of_an_older_version_is_accepted_and_marked(project):
    out = project / "runs" / "t"
    _run(project, out)
    (out / MARKER).unlink()  # what an older workbench left: root files and stage folders with manifests
    (out / ".tmp-beta-123").mkdir()  # and leftovers of a killed run
    (out / ".metrics.json.tmp4567").write_text("{")
    m = _run(project, out)
    assert m["alpha"]["skipped"] and m["beta"]["skipped"]
    assert (out / MARKER).is_file() and not (out / ".tmp-beta-123").exists() and not (out / ".metrics.json.tmp4567").exists()


@pytest.mark.parametrize("entry", ["notes.txt", ".tmp-nosuchstage-1/", ".tmp-beta-x/", "alpha.bak/", ".metrics.json.tmpx"])
def test_an_unmarked_folder_with_anything_else_is_refused(project, entry):
    out = project / "runs" / "t"
    _run(project, out)
    (out / MARKER).unlink()
    if entry.endswith("/"):
        (out / entry).mkdir()
    else:
        (out / entry).write_text("x")
    before = tree_hashes(out)
    with pytest.raises(InputError, match=f"not a workbench run folder .*{re.escape(entry.rstrip('/'))}"):
        _run(project, out)
    assert tree_hashes(out) == before


def test_a_failed_run_in_an_older_run_folder_takes_its_marker_back(project):
    out = project / "runs" / "t"
    _run(project, out)
    (out / MARKER).unlink()
    before = tree_hashes(out)
    with pytest.raises(InputError):
        _run(project, out, "beta.gain=2")
    assert tree_hashes(out) == before


def test_a_failed_first_run_into_an_empty_folder_leaves_it_empty(project):
    (project / "empty").mkdir()
    with pytest.raises(InputError):
        _run(project, project / "empty", "beta.gain=2")
    assert list((project / "empty").iterdir()) == []


# ---------------------------------------------------------------------------- file-system faults
def test_out_under_a_file_and_an_uncreatable_folder_are_one_line(project, capfd):
    for out in (project / "p.yaml", project / "p.yaml" / "run", Path("/proc/workbench-run")):
        if out.parts[1] == "proc" and not Path("/proc/self").exists():
            continue
        code, lines = _cli(project, out, capfd)
        assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {out}: "), lines
        assert "internal error" not in lines[0]


def _read_only(folder: Path, monkeypatch) -> None:
    """Make ``folder`` read-only. chmod does not stop root, so as root the file system's answer
    (EACCES from mkdir and open below ``folder``) is injected instead."""
    folder.chmod(0o555)
    if os.geteuid() != 0:
        return
    real_mkdir, real_open = os.mkdir, os.open

    def refused(real):
        def call(path, *a, **k):
            if Path(path).absolute().is_relative_to(folder) and Path(path).absolute() != folder:
                raise PermissionError(13, "Permission denied", str(path))
            return real(path, *a, **k)
        return call

    monkeypatch.setattr(os, "mkdir", refused(real_mkdir))
    monkeypatch.setattr(os, "open", refused(real_open))


def test_a_read_only_folder_is_one_line(project, capfd, monkeypatch):
    ro = project / "ro"
    ro.mkdir()
    _read_only(ro, monkeypatch)
    try:
        for out in (ro, ro / "run"):
            code, lines = _cli(project, out, capfd)
            assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {out}: cannot write"), lines
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_an_unwritable_snapshot_path_is_one_line(project, capfd):
    capfd.readouterr()
    code = cli.main(["-q", "view", str(project / "runs" / "none"), "--snapshot", str(project / "p.yaml" / "x.png")])
    lines = capfd.readouterr().err.splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {project / 'p.yaml' / 'x.png'}: --snapshot: "), lines


# ---------------------------------------------------------------------------- changed outputs are not skipped
@pytest.mark.parametrize("change", ["edit", "delete", "delete-nested"])
def test_a_changed_output_file_makes_its_stage_run_again(project, caplog, change):
    out = project / "runs" / "t"
    _run(project, out)
    target = out / "alpha" / ("sub/more.txt" if change == "delete-nested" else "value.txt")
    if change == "edit":
        target.write_text("9.0\n")
    else:
        target.unlink()
    CALLS.clear()
    with caplog.at_level(logging.INFO, logger="workbench"):
        m = _run(project, out)
    assert CALLS == ["alpha"] and not m["alpha"]["skipped"] and m["beta"]["skipped"]
    said = [r.getMessage() for r in caplog.records if str(target) in r.getMessage()]
    assert len(said) == 1 and ("changed" if change == "edit" else "missing") in said[0], said
    assert (out / "alpha" / "value.txt").read_text() == "1.0\n" and (out / "alpha" / "sub" / "more.txt").is_file()


# ---------------------------------------------------------------------------- one run at a time
HOLDER = """
import sys, time
from pathlib import Path
from workbench.run_claim import RunLayout, claimed_run_folder
with claimed_run_folder(Path(sys.argv[1]), RunLayout((), ())):
    print("held", flush=True)
    time.sleep(120)
"""


def test_a_second_process_is_told_the_folder_is_busy_and_a_killed_holders_lock_is_free(tmp_path):
    out = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=env())
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match=rf"run folder busy \(pid {holder.pid}\)"):
            with claimed_run_folder(out, RunLayout((), ())):
                pass
        holder.send_signal(signal.SIGKILL)  # the OS drops its lock; its lock file stays behind
        holder.wait(timeout=30)
        assert (out / LOCK).is_file()
        with claimed_run_folder(out, RunLayout((), ())):
            assert (out / LOCK).read_text() == f"{os.getpid()}\n"
        assert not (out / LOCK).exists()
    finally:
        holder.kill()
        holder.wait(timeout=30)


def test_workbench_run_on_a_folder_another_run_holds_exits_2_and_touches_nothing(tmp_path):
    """A real ``workbench run`` (second process) against a folder this test process holds: it
    stops at the lock, before its checks (which would fail on this rig without landmark files)."""
    (tmp_path / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "p.yaml").write_text(f"name: t\nrig: rig.yaml\ngeneric: {GENERIC_CARD}\nstages: [landmarks]\n")
    out = tmp_path / "runs" / "t"
    with claimed_run_folder(out, RunLayout(("landmarks",), ("config.yaml", "metrics.json"))):
        (out / "config.yaml").write_text("name: t\n")
        before = tree_hashes(out)
        proc = run_cli(["-q", "run", str(tmp_path / "p.yaml"), "--out", str(out)], cwd=tmp_path, timeout=300)
        lines = proc.stderr.splitlines()
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert lines[0].startswith(f"error: {out}: run folder busy (pid {os.getpid()})"), lines
        assert tree_hashes(out) == before
    assert (out / "config.yaml").read_text() == "name: t\n" and not (out / LOCK).exists()


def test_an_unknown_preset_is_a_preset_error(tmp_path, capfd):
    """``view --preset nosuch`` names ``--preset``, not ``--layers``."""
    (tmp_path / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "config.yaml").write_text(f"name: t\nrig: {tmp_path / 'rig.yaml'}\ngeneric: {GENERIC_CARD}\nstages: []\n")
    capfd.readouterr()
    code = cli.main(["-q", "view", str(tmp_path), "--preset", "nosuch", "--snapshot", str(tmp_path / "x.png")])
    lines = capfd.readouterr().err.splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {tmp_path}: --preset: this run has no preset 'nosuch'"), lines


def test_a_folder_that_vanishes_before_its_lock_is_made_again(tmp_path, monkeypatch):
    """Another run made the folder and removed it (its checks failed) between this run's mkdir and lock."""
    from workbench import run_claim

    out = tmp_path / "run"
    real_lock, calls = run_claim._lock, []

    def lock_after_the_other_run_removed_it(run_dir):
        calls.append(run_dir)
        if len(calls) == 1:
            shutil.rmtree(run_dir)
        return real_lock(run_dir)

    monkeypatch.setattr(run_claim, "_lock", lock_after_the_other_run_removed_it)
    with claimed_run_folder(out, RunLayout((), ())) as claim:
        assert claim.created == out and (out / MARKER).is_file() and len(calls) == 2
    assert not (out / LOCK).exists()


def test_an_out_that_is_a_symlink_loop_is_one_line(project, capfd):
    os.symlink(project / "loop", project / "loop")
    code, lines = _cli(project, project / "loop", capfd)
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {project / 'loop'}: "), lines
    assert "internal error" not in lines[0]

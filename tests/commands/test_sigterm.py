"""``kill`` (SIGTERM) ends a workbench command quietly: no glog stack trace from pycolmap's handler."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.support.annotate_rig import annotate_rig, annotate_run

ROOT = Path(__file__).resolve().parents[2]


def test_sigterm_ends_the_annotate_server_without_a_stack_trace(tmp_path):
    """With a run (its cameras: the re-triangulation imports pycolmap, whose glog handler printed a trace)."""
    rig, run = annotate_rig(tmp_path), annotate_run(tmp_path)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "workbench", "annotate", str(rig), "--run", str(run), "--no-browser", "--port", "0"],
                         cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        line = ""
        while "serving" not in line and time.monotonic() < deadline and p.poll() is None:
            line = p.stdout.readline()
        assert "serving" in line, p.stderr.read()
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == -signal.SIGTERM
    assert "Aborted at" not in err and "stack trace" not in err, err

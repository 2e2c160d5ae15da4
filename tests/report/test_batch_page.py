"""The batch summary page sorts each of its tables by the clicked column, in a real browser."""

from __future__ import annotations

import re
import subprocess

from tests.stages.test_report import chromium
from workbench.report.batch import batch_page

ROWS = [{"subject": s, "rig": f"/r/{s}/rig.yaml", "run": f"/nowhere/{s}", "status": "ok", "error": None, "wall_s": t,
         "figures": {"a.x_mm": x, "b.y_px": y}} for s, t, x, y in (("s0", 3.0, 2.0, 9.0), ("s1", 1.0, 3.0, 7.0), ("s2", 2.0, 1.0, 8.0))]

CLICK = """<script>window.addEventListener('load', () => {
  const [subjects, spread] = document.querySelectorAll('table');
  subjects.tHead.rows[0].cells[3].click();  // time s, ascending
  spread.tHead.rows[0].cells[1].click();
  spread.tHead.rows[0].cells[1].click();  // median, descending
  document.body.dataset.subjects = Array.from(subjects.tBodies[0].rows, r => r.cells[0].textContent).join(',');
  document.body.dataset.spread = Array.from(spread.tBodies[0].rows, r => r.cells[0].textContent).join(',');
});</script></body>"""


def test_each_table_sorts_by_its_own_column(tmp_path):
    exe = chromium()
    page = tmp_path / "index.html"
    page.write_text(batch_page(ROWS, tmp_path).replace("</body>", CLICK))
    r = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", f"--user-data-dir={tmp_path / 'p'}",
                        "--virtual-time-budget=3000", "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-1000:]
    assert re.search(r'data-subjects="s1,s2,s0"', r.stdout), r.stdout[-500:]
    assert re.search(r'data-spread="b.y_px,a.x_mm"', r.stdout), r.stdout[-500:]
    assert "<td>own</td>" in page.read_text()

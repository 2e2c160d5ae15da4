"""The batch summary page: one self-contained HTML file over every subject of a ``workbench batch``.

A table (one row a subject: status, error line, time, its calibration (its own, or the shared run it
took it from), key figures; click a heading to sort), a
thumbnail of each subject's head (its export preview, else its texture) linking to its report,
and per key figure its spread over the set: median, the robust spread (1.4826 MAD) and every
subject whose robust z-score ``|x - median| / (1.4826 MAD)`` exceeds :data:`OUTLIER_Z` flagged
(Iglewicz & Hoaglin's 3.5 rule for the modified z-score). Images are embedded, the sort script
is inline: no server, no network.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from workbench.io.images import read_image
from workbench.report.html import png_data_uri

OUTLIER_Z = 3.5
"""Robust z-score above which a subject's figure is flagged (Iglewicz & Hoaglin 1993)."""

THUMB_PX = 160

_SORT_JS = """
document.querySelectorAll('th').forEach(th => th.addEventListener('click', () => {
  const col = th.cellIndex, body = th.closest('table').tBodies[0], rows = Array.from(body.rows);
  const up = th.dataset.dir !== 'up'; th.dataset.dir = up ? 'up' : 'down';
  const key = r => { const t = r.cells[col].dataset.v ?? r.cells[col].textContent; const n = parseFloat(t); return isNaN(n) ? t : n; };
  rows.sort((a, b) => (key(a) > key(b) ? 1 : key(a) < key(b) ? -1 : 0) * (up ? 1 : -1));
  rows.forEach(r => body.appendChild(r));
}));
"""


def outliers(values: dict[str, float]) -> tuple[float, float, set[str]]:
    """(median, robust spread 1.4826 MAD, subjects whose robust z exceeds :data:`OUTLIER_Z`) of
    ``values`` {subject: figure}; no outliers with fewer than 3 values or no spread."""
    v = np.array(list(values.values()), dtype=np.float64)
    med = float(np.median(v)) if len(v) else float("nan")
    spread = float(1.4826 * np.median(np.abs(v - med))) if len(v) else float("nan")
    if len(v) < 3 or not spread > 0:
        return med, spread, set()
    return med, spread, {k for k, x in values.items() if abs(x - med) / spread > OUTLIER_Z}


def _thumb(run: Path) -> str:
    for rel in ("export/preview.png", "texture/texture.png"):
        if (run / rel).is_file():
            return f'<img src="{png_data_uri(read_image(run / rel), THUMB_PX)}" alt="{html.escape(rel)}">'
    return ""


def _calibration(row: dict) -> str:
    """Where a subject's calibration came from: the shared run's folder name, or its own run."""
    src = row.get("calibration_from")
    return f"shared: {html.escape(Path(src).name)}" if src else "own"


def batch_page(rows: list[dict], out: Path) -> str:
    """The page for ``rows`` (the batch's subject rows, :func:`workbench.commands.batch.run_subject`)."""
    keys = sorted({k for r in rows for k in r.get("figures", {})})
    flagged = {k: outliers({r["subject"]: r["figures"][k] for r in rows if k in r.get("figures", {})}) for k in keys}
    head = "".join(f"<th>{html.escape(h)}</th>" for h in ["subject", "head", "status", "time s", "calibration", *keys])
    body = []
    for r in rows:
        run = Path(r["run"])
        link = run / "report.html"
        name = html.escape(r["subject"])
        if link.is_file():
            name = f'<a href="{html.escape(str(link.relative_to(out.resolve()) if link.is_relative_to(out.resolve()) else link))}">{name}</a>'
        status = html.escape(r["status"]) + (f'<div class="err">{html.escape(r["error"])}</div>' if r.get("error") else "")
        cells = [f"<td>{name}</td>", f"<td>{_thumb(run) if r['status'] == 'ok' else ''}</td>",
                 f'<td class="{"ok" if r["status"] == "ok" else "bad"}">{status}</td>', f"<td>{r.get('wall_s', '')}</td>",
                 f"<td>{_calibration(r)}</td>"]
        for k in keys:
            x = r.get("figures", {}).get(k)
            cls = ' class="out"' if r["subject"] in flagged[k][2] else ""
            cells.append(f'<td{cls} data-v="{"" if x is None else x}">{"" if x is None else f"{x:.4g}"}</td>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    spread = "".join(f"<tr><td>{html.escape(k)}</td><td>{m:.4g}</td><td>{s:.4g}</td><td>{html.escape(', '.join(sorted(o))) or '-'}</td></tr>"
                     for k, (m, s, o) in flagged.items())
    ok = sum(r["status"] == "ok" for r in rows)
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>batch: {ok} of {len(rows)} subjects</title>
<style>body{{font-family:sans-serif;margin:1.5em}}table{{border-collapse:collapse;margin-bottom:1.5em}}
td,th{{border:1px solid #ccc;padding:3px 6px;vertical-align:top}}th{{cursor:pointer;background:#eee}}
.bad{{color:#a00}}.err{{font-size:85%;max-width:28em}}.out{{background:#fdd}}</style></head>
<body><h1>Batch: {ok} of {len(rows)} subjects done</h1>
<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>
<h2>Spread over the set</h2><p>Flagged: robust z-score above {OUTLIER_Z} (1.4826 MAD about the median).</p>
<table><thead><tr><th>figure</th><th>median</th><th>1.4826 MAD</th><th>flagged</th></tr></thead><tbody>{spread}</tbody></table>
<script>{_SORT_JS}</script></body></html>
"""

"""A self-contained HTML report: the run, its stage times and warnings, every stage's figures and pictures.

Images are embedded as base64 PNG data URIs (downscaled to at most ``max_px`` on their
longer side), histograms are drawn with matplotlib (Agg), styles are inline; the page needs no
server and no network. A small inline script checks on load that every image decoded and that
no element's content is wider than the element, and writes the counts into
``<body data-images-ok=... data-images-bad=... data-overflow=...>`` (tests read them).

What describes this invocation rather than its results (date, command, stage times, which
stages were skipped, the run's warnings) sits between :data:`RECORD_START` and
:data:`RECORD_END`: the rest of the page is byte-identical between runs with the same inputs.
"""

from __future__ import annotations

import base64
import html
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from workbench.io.images import encode_png, read_image, shrink
from workbench.report.tables import Table, figure_blocks, fmt, unit_of
from workbench.report.targets import Target

RECORD_START, RECORD_END = "<!-- run record -->", "<!-- /run record -->"


@dataclass
class Section:
    """One stage's part of the report."""

    title: str
    figures: dict[str, Any] = field(default_factory=dict)
    images: list[tuple[str, Path]] = field(default_factory=list)
    histograms: list[tuple[str, list[float]]] = field(default_factory=list)


@dataclass
class Page:
    """Everything the page shows: ``record`` is the run record (:class:`workbench.pipeline.StageContext`),
    ``targets`` the README's (judged only when ``judge``: the run has ground truth)."""

    title: str
    sections: list[Section]
    record: dict = field(default_factory=dict)
    version: str = ""
    config: str = ""
    targets: dict[str, Target] = field(default_factory=dict)
    judge: bool = False
    max_px: int = 1024


def without_run_record(page: str) -> str:
    """``page`` without its run record: what two runs with the same inputs have in common."""
    return re.sub(re.escape(RECORD_START) + ".*?" + re.escape(RECORD_END), "", page, flags=re.S)


def png_data_uri(img: np.ndarray, max_px: int = 1024) -> str:
    """RGB/grey uint8 image -> ``data:image/png;base64,...`` (downscaled to fit ``max_px``)."""
    return "data:image/png;base64," + base64.b64encode(encode_png(shrink(img, max_px))).decode()


def histogram_png(values: list[float], title: str) -> np.ndarray:
    """A histogram of ``values`` as an RGB image (matplotlib, Agg backend, fixed size); the x axis
    is labelled with the figure's unit."""
    # Here, not at module level: the Agg backend must be chosen before pyplot loads, and only when drawing.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.0, 2.6), dpi=100)
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    ax.hist(v, bins=min(30, max(5, len(v) // 3)), color="#4a7fb0", edgecolor="white")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(unit_of(title) or "value", fontsize=8)
    ax.set_ylabel("count", fontsize=8)
    ax.tick_params(labelsize=8)
    if len(v):
        ax.axvline(np.median(v), color="#c0392b", lw=1, label=f"median {np.median(v):.3g}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    data = np.frombuffer(buf.getvalue(), np.uint8)
    return cv2.cvtColor(cv2.imdecode(data, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def _leaves(figures: dict[str, Any], prefix: str = ""):
    """Depth-first (dotted key, value) of every non-dict value of nested figures, in order."""
    for k, v in figures.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            yield from _leaves(v, key)
        else:
            yield key, v


def numeric_lists(figures: dict[str, Any], prefix: str = "") -> list[tuple[str, list[float]]]:
    """Every list of >= 5 numbers in the figures (these get histograms), with its dotted key."""
    return [(key, [float(x) for x in v]) for key, v in _leaves(figures, prefix)
            if isinstance(v, list) and len(v) >= 5 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)]


def _e(text: Any) -> str:
    return html.escape(str(text))


def _key(key: str) -> str:
    """A dotted figure key, escaped, breakable only after its dots and underscores."""
    return "<wbr>".join(_e(p) for p in re.split(r"(?<=[._])", key))


_STYLE = """
body{font:14px/1.45 system-ui,sans-serif;margin:0;color:#222;background:#f6f6f4}
header{background:#26323d;color:#fff;padding:14px 24px}header h1{margin:0 0 4px;font-size:20px}
header .meta{font-size:13px;color:#cfd8df}header code{color:#fff;overflow-wrap:anywhere}
main{padding:8px 24px 40px;max-width:1232px}section{background:#fff;border-radius:6px;margin:16px 0;padding:12px 18px;box-shadow:0 1px 2px #0002}
h2{font-size:17px;margin:4px 0 10px}h3{font-size:14px;margin:12px 0 4px;color:#444}
table{border-collapse:collapse;font-size:13px;margin:4px 0 10px}caption{text-align:left;font-size:12px;color:#555;padding:2px 0}
th,td{border-bottom:1px solid #eee;padding:2px 10px 2px 2px;text-align:left;vertical-align:top;word-break:normal;overflow-wrap:normal}
td.num{text-align:right;font-variant-numeric:tabular-nums}td.key{font-family:monospace;color:#444}
.tables{display:flex;flex-wrap:wrap;gap:4px 28px;align-items:flex-start}
.met{color:#1e7b34;font-weight:600}.unmet{color:#b3261e;font-weight:600}
.warn li{color:#8a4b00}pre{white-space:pre-wrap;overflow-wrap:anywhere;font-size:12px;background:#f3f3f0;padding:8px}
.gallery{display:flex;flex-wrap:wrap;gap:12px;margin-top:10px}figure{margin:0;max-width:520px}
figure img{max-width:100%;box-sizing:border-box;border:1px solid #ddd;background:#000}figcaption{font-size:12px;color:#666;overflow-wrap:anywhere}
"""

_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img'), ok = 0, bad = 0, over = [];
  imgs.forEach(function (im) { if (im.complete && im.naturalWidth > 0) { ok++; } else { bad++; } });
  document.querySelectorAll('header, header *, main, main *').forEach(function (el) {
    if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) { over.push(el.tagName + (el.id ? '#' + el.id : '')); }
  });
  if (document.documentElement.scrollWidth > window.innerWidth + 1) { over.push('page'); }
  document.body.dataset.imagesOk = ok; document.body.dataset.imagesBad = bad;
  document.body.dataset.overflow = over.length; document.body.dataset.overflowWhat = over.slice(0, 10).join(' ');
});
"""


def _header(page: Page) -> str:
    r = page.record
    parts = [f"<header><h1>{_e(page.title)}</h1>", RECORD_START,
             f"<div class='meta'>run <b>{_e(r.get('name', ''))}</b> · {_e(r.get('started', 'date unknown'))} (UTC) · "
             f"workbench {_e(page.version)}</div>"]
    if r.get("command"):
        parts.append(f"<div class='meta'>command: <code>{_e(r['command'])}</code></div>")
    parts.append(RECORD_END + "</header>")
    return "".join(parts)


def _run_part(page: Page) -> str:
    """The run's stage times (and which were skipped), its warnings and its resolved config."""
    stages = page.record.get("stages", {})
    rows = "".join(
        f"<tr><td>{_e(name)}</td><td>{'skipped: unchanged' if s.get('skipped') else 'ran'}</td>"
        f"<td class='num'>{fmt(s.get('wall_s'))}</td><td class='num'>{len(s.get('warnings', []))}</td></tr>"
        for name, s in stages.items())
    out = ["<section id='run'><h2>This run</h2>"]
    if page.judge:
        verdicts = [t.met(v) for sec in page.sections for _, v, t in judged(sec.title, sec.figures, page.targets)]
        if verdicts:
            out.append(f"<p id='targets-met'>{sum(verdicts)} of {len(verdicts)} of the README's targets met "
                       f"(the rig has ground truth; each stage lists its own).</p>")
    out.append(RECORD_START)
    if rows:
        out.append("<table id='stage-times'><caption>stage times (s; a skipped stage shows the time of the run that made it)"
                   "</caption><tr><th>stage</th><th>status</th><th>time (s)</th><th>warnings</th></tr>" + rows + "</table>")
    warnings = [(name, w) for name, s in stages.items() for w in s.get("warnings", [])]
    if warnings:
        out.append("<h3>Warnings</h3><ul class='warn' id='warnings'>" + "".join(f"<li><b>{_e(n)}</b>: {_e(w)}</li>" for n, w in warnings) + "</ul>")
    else:
        out.append("<p id='warnings'>No warnings.</p>")
    out.append(RECORD_END)
    if page.config:
        out.append(f"<details><summary>resolved config</summary><pre>{_e(page.config)}</pre></details>")
    out.append("</section>")
    return "".join(out)


def judged(name: str, figures: dict, targets: dict[str, Target]) -> list[tuple[str, float, Target]]:
    """``(key within the stage, value, target)`` of every target that judges a figure of stage ``name``."""
    out = []
    for key, t in targets.items():
        stage, _, rest = key.partition(".")
        v = figures
        for part in rest.split("."):
            v = v.get(part) if isinstance(v, dict) else None
        if stage == name and isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append((rest, float(v), t))
    return out


def _targets_table(name: str, figures: dict, page: Page) -> str:
    """The README's targets of this stage's figures, each with the run's value and met / not met."""
    rows = []
    for rest, v, t in judged(name, figures, page.targets):
        ok = t.met(v)
        rows.append(f"<tr><td class='key'>{_key(rest)}</td><td class='num'>{fmt(v)}</td><td>{_e(unit_of(rest))}</td>"
                    f"<td>{_e(t.text())}</td><td class='{'met' if ok else 'unmet'}'>{'met' if ok else 'not met'}</td></tr>")
    if not rows:
        return ""
    return ("<table class='targets'><caption>against the README's targets</caption><tr><th>figure</th><th>measured</th>"
            "<th>unit</th><th>target</th><th></th></tr>" + "".join(rows) + "</table>")


def _cell(v: Any) -> str:
    """A table cell: numbers right-aligned, text left."""
    num = isinstance(v, (int, float)) and not isinstance(v, bool)
    return f"<td class='num'>{_e(fmt(v))}</td>" if num else f"<td>{_e(fmt(v))}</td>"


def _table_html(t: Table) -> str:
    unit = unit_of(t.key)
    caption = f"<caption>{_key(t.key)}{' (' + _e(unit) + ')' if unit else ''}</caption>"
    if len(t.rows) == 1 and len(t.columns) > 6:  # a long row reads better as a column
        body = "".join(f"<tr><td class='key'>{_key(c)}</td>{_cell(v)}</tr>" for c, v in zip(t.columns, t.rows[0][1]))
        return f"<table>{caption}{body}</table>"
    head = "<tr>" + ("<th></th>" if t.rows[0][0] else "") + "".join(f"<th>{_key(c)}</th>" for c in t.columns) + "</tr>"
    body = "".join("<tr>" + (f"<td class='key'>{_e(name)}</td>" if name else "") +
                   "".join(_cell(v) for v in cells) + "</tr>" for name, cells in t.rows)
    return f"<table>{caption}{head}{body}</table>"


def _section(s: Section, page: Page) -> str:
    parts = [f"<section id='{_e(s.title)}'><h2>{_e(s.title)}</h2>"]
    if page.judge:
        parts.append(_targets_table(s.title, s.figures, page))
    gallery = [(cap, png_data_uri(read_image(p), page.max_px)) for cap, p in s.images]
    gallery += [(f"histogram: {k}", png_data_uri(histogram_png(v, k), page.max_px)) for k, v in s.histograms]
    if gallery:
        parts.append("<div class='gallery'>" + "".join(
            f"<figure><img alt='{_e(c)}' src='{uri}'><figcaption>{_e(c)}</figcaption></figure>" for c, uri in gallery) + "</div>")
    single, tables = figure_blocks(s.figures)
    parts.append("<div class='tables'>")
    if single:
        parts.append("<table><caption>figures</caption><tr><th>figure</th><th>value</th><th>unit</th></tr>" + "".join(
            f"<tr><td class='key'>{_key(k)}</td>{_cell(v)}<td>{_e(unit_of(k))}</td></tr>" for k, v in single)
            + "</table>")
    parts += [_table_html(t) for t in tables]
    parts.append("</div></section>")
    return "".join(parts)


def render_html(page: Page) -> str:
    """The whole report page as a string (deterministic for the same inputs, run record aside)."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width'><title>{_e(page.title)}</title>",
             f"<style>{_STYLE}</style></head><body>", _header(page), "<main>", _run_part(page)]
    parts += [_section(s, page) for s in page.sections]
    parts.append(f"</main><script>{_SCRIPT}</script></body></html>\n")
    return "".join(parts)

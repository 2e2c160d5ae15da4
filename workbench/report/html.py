"""A self-contained HTML report: every stage's figures and pictures in one file.

Images are embedded as base64 PNG data URIs (downscaled to at most ``max_px`` on their
longer side), histograms are drawn with matplotlib (Agg), styles are inline; the page needs no
server and no network. A small inline script checks on load that every image decoded and
writes the count into ``<body data-images-ok=... data-images-bad=...>`` (tests read it).
"""

from __future__ import annotations

import base64
import html
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from workbench.io.images import encode_png, read_image


@dataclass
class Section:
    """One stage's part of the report."""

    title: str
    figures: dict[str, Any] = field(default_factory=dict)
    images: list[tuple[str, Path]] = field(default_factory=list)
    histograms: list[tuple[str, list[float]]] = field(default_factory=list)


def png_data_uri(img: np.ndarray, max_px: int = 1024) -> str:
    """RGB/grey uint8 image -> ``data:image/png;base64,...`` (downscaled to fit ``max_px``)."""
    h, w = img.shape[:2]
    s = min(1.0, max_px / max(h, w))
    if s < 1.0:
        img = cv2.resize(img, (max(1, round(w * s)), max(1, round(h * s))), interpolation=cv2.INTER_AREA)
    return "data:image/png;base64," + base64.b64encode(encode_png(img)).decode()


def histogram_png(values: list[float], title: str) -> np.ndarray:
    """A histogram of ``values`` as an RGB image (matplotlib, Agg backend, fixed size)."""
    # Here, not at module level: the Agg backend must be chosen before pyplot loads, and only when drawing.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.0, 2.6), dpi=100)
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    ax.hist(v, bins=min(30, max(5, len(v) // 3)), color="#4a7fb0", edgecolor="white")
    ax.set_title(title, fontsize=9)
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


def flatten(figures: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Nested figures -> dotted (key, value) rows; long numeric lists are summarised."""
    rows = []
    for key, v in _leaves(figures, prefix):
        if isinstance(v, list) and len(v) > 8 and all(isinstance(x, (int, float)) for x in v):
            a = np.asarray(v, dtype=np.float64)
            rows.append((key, f"{len(a)} values, median {np.median(a):.4g}, max {a.max():.4g}"))
        else:
            rows.append((key, v))
    return rows


def numeric_lists(figures: dict[str, Any], prefix: str = "") -> list[tuple[str, list[float]]]:
    """Every list of >= 5 numbers in the figures (these get histograms), with its dotted key."""
    return [(key, [float(x) for x in v]) for key, v in _leaves(figures, prefix)
            if isinstance(v, list) and len(v) >= 5 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)]


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


_STYLE = """
body{font:14px/1.45 system-ui,sans-serif;margin:0;color:#222;background:#f6f6f4}
header{background:#26323d;color:#fff;padding:14px 24px}header h1{margin:0;font-size:20px}
main{padding:8px 24px 40px}section{background:#fff;border-radius:6px;margin:16px 0;padding:12px 18px;box-shadow:0 1px 2px #0002}
h2{font-size:17px;margin:4px 0 10px}.figures{column-width:300px;column-gap:28px;font-size:13px;margin-top:10px}
.kv{display:flex;justify-content:space-between;gap:12px;break-inside:avoid;border-bottom:1px solid #eee;padding:1px 2px}
.kv span:first-child{color:#555;font-family:monospace;overflow-wrap:anywhere}.kv span:last-child{text-align:right}
.gallery{display:flex;flex-wrap:wrap;gap:12px;margin-top:10px}figure{margin:0;max-width:520px}
figure img{max-width:100%;border:1px solid #ddd;background:#000}figcaption{font-size:12px;color:#666}
#imgcheck{font-size:12px;color:#666}
"""

_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img'), ok = 0, bad = 0;
  imgs.forEach(function (im) { if (im.complete && im.naturalWidth > 0) { ok++; } else { bad++; } });
  document.body.dataset.imagesOk = ok; document.body.dataset.imagesBad = bad;
  document.getElementById('imgcheck').textContent = ok + ' images decoded' + (bad ? ', ' + bad + ' FAILED' : '');
});
"""


def render_html(title: str, sections: list[Section], max_px: int = 1024) -> str:
    """The whole report page as a string (deterministic for the same inputs)."""
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><header><h1>{html.escape(title)}</h1>",
             "<div id='imgcheck'></div></header><main>"]
    for s in sections:
        parts.append(f"<section id='{html.escape(s.title)}'><h2>{html.escape(s.title)}</h2>")
        rows = flatten(s.figures)
        gallery = [(cap, png_data_uri(read_image(p), max_px)) for cap, p in s.images]
        gallery += [(f"histogram: {k}", png_data_uri(histogram_png(v, k), max_px)) for k, v in s.histograms]
        if gallery:
            parts.append("<div class='gallery'>")
            parts += [f"<figure><img alt='{html.escape(c)}' src='{uri}'><figcaption>{html.escape(c)}</figcaption></figure>" for c, uri in gallery]
            parts.append("</div>")
        if rows:
            parts.append("<div class='figures'>" + "".join(f"<div class='kv'><span>{html.escape(k)}</span><span>{html.escape(_fmt(v))}</span></div>" for k, v in rows) + "</div>")
        parts.append("</section>")
    parts.append(f"</main><script>{_SCRIPT}</script></body></html>\n")
    return "".join(parts)

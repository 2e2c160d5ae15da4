"""Run every benchmark script in this folder, print one table, write it as JSON.

Each ``bench_<topic>.py`` exposes ``run() -> list[dict]`` with rows
``{"figure", "unit", "ours", "peer", "peer_name", "target"}`` (peer fields may be None).
The peer library's figure is measured in the same run, so the ratio compares like with like.

    python -m benchmarks.run [TOPIC ...] [--json benchmarks/results/latest.json]
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent


def discover(topics: list[str]) -> list[Path]:
    scripts = sorted(HERE.glob("bench_*.py"))
    if topics:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in topics]
    return scripts


def load(script: Path):
    """The benchmark module of ``script`` (``benchmarks.bench_<topic>``), imported as part of the package."""
    return importlib.import_module(f"{__package__ or 'benchmarks'}.{script.stem}")


def fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def table(rows: list[dict]) -> str:
    head = ["benchmark", "figure", "unit", "ours", "peer", "peer library", "ours/peer", "target"]
    body = []
    for r in rows:
        ratio = r["ours"] / r["peer"] if isinstance(r.get("peer"), (int, float)) and r.get("peer") and isinstance(r.get("ours"), (int, float)) else None
        body.append([r["bench"], r["figure"], r.get("unit", ""), fmt(r.get("ours")), fmt(r.get("peer")),
                     r.get("peer_name") or "-", fmt(ratio), r.get("target") or "-"])
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    line = lambda cells: "  ".join(str(c).ljust(w) for c, w in zip(cells, widths))
    return "\n".join([line(head), line(["-" * w for w in widths])] + [line(b) for b in body])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("topics", nargs="*", help="only these benchmarks (bench_<topic>.py)")
    ap.add_argument("--json", type=Path, default=HERE / "results" / "latest.json")
    ap.add_argument("--list", action="store_true", help="import every selected benchmark module and list it; run none")
    args = ap.parse_args(argv)
    if args.list:
        for script in discover(args.topics):
            mod = load(script)
            print(f"{script.stem.removeprefix('bench_'):<24} {(mod.__doc__ or '').strip().splitlines()[0]}")
        return 0
    rows, failed = [], []
    for script in discover(args.topics):
        t0 = time.perf_counter()
        try:
            for r in load(script).run():
                rows.append({"bench": script.stem.removeprefix("bench_"), **r})
        except Exception:  # a broken benchmark is reported, the others still run
            failed.append(script.name)
            traceback.print_exc()
        print(f"# {script.name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    print(table(rows))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"machine": platform.platform(), "python": platform.python_version(),
                                     "rows": rows, "failed": failed}, indent=2) + "\n")
    print(f"\nwritten: {args.json}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

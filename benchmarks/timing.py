"""The benchmarks' one timing helper: the best wall time of a few runs.

Imported as ``from benchmarks.timing import best_of`` (the benchmarks are a package, run from
the repository root: ``python -m benchmarks.run`` or ``python -m benchmarks.bench_<topic>``).
"""

from __future__ import annotations

import time
from typing import Callable, TypeVar

T = TypeVar("T")


def best_of(fn: Callable[[], T], repeat: int = 3) -> tuple[float, T]:
    """Call ``fn()`` ``repeat`` times; (the shortest wall time, s; the last call's result).

    The minimum is the figure least disturbed by other load on a shared machine.
    """
    best, out = float("inf"), None
    for _ in range(max(1, int(repeat))):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out

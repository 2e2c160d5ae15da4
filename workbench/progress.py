"""Terminal output: logging through rich, and progress bars that only appear on a terminal.

On a terminal every long step shows a bar with its elapsed time and ETA; CI logs and redirected
output get one plain line per phase instead (and no bar frames); ``-q`` silences both.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterable, Iterator, Sequence

from rich.console import Console
from rich.logging import RichHandler
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

console = Console(stderr=True)


def setup_logging(verbose: bool = False, quiet: bool = False) -> None:
    """Route the ``workbench`` logger to stderr: INFO by default, DEBUG with -v, WARNING with -q."""
    level = logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO
    logger = logging.getLogger("workbench")
    logger.handlers.clear()
    if console.is_terminal:
        handler: logging.Handler = RichHandler(console=console, show_path=verbose, show_time=False, markup=False)
        handler.setFormatter(logging.Formatter("%(message)s"))
    else:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(levelname)s %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False


def no_progress(iterable: Iterable, total: int | None = None, description: str = "", announce: bool = False) -> Iterable:
    """The progress function of a context without output: the items, nothing shown."""
    return iterable


def progress_for(quiet: bool = False):
    """A ``progress(iterable, total=None, description="", announce=False)`` function for stage contexts.

    On a terminal: a transient bar over the items with elapsed time and ETA. Otherwise one INFO
    line as the phase starts (``description (N steps)``), or with ``announce`` one line per item
    (``description: item``, for named steps). Nothing with ``quiet``.
    """
    say = logging.getLogger("workbench").info

    def progress(iterable: Iterable, total: int | None = None, description: str = "", announce: bool = False) -> Iterator:
        if total is None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        if quiet:
            yield from iterable
            return
        if not console.is_terminal:
            if not announce:
                say("%s (%s steps)", description, total if total is not None else "?")
            for item in iterable:
                if announce:
                    say("%s: %s", description, item)
                yield item
            return
        cols = [TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                TimeElapsedColumn(), TimeRemainingColumn()]
        with Progress(*cols, console=console, transient=True) as bar:
            task = bar.add_task(description, total=total)
            for item in iterable:
                if announce:
                    bar.update(task, description=f"{description}: {item}")
                yield item
                bar.advance(task)

    return progress


class Steps:
    """Named steps of one phase shown through a progress function, for work that is not a loop::

        step = Steps(ctx.progress, "texture", ["bake", "write"])
        step("bake"); ...; step("write"); ...; step.done()

    Each call ends the previous step and starts the named one (which must come next).
    """

    def __init__(self, progress, description: str, names: Sequence[str]) -> None:
        self.names = list(names)
        self._it = iter(progress(self.names, total=len(self.names), description=description, announce=True))

    def __call__(self, name: str) -> None:
        got = next(self._it)
        if got != name:
            raise RuntimeError(f"step {name!r} out of order (expected {got!r})")

    def done(self) -> None:
        """End the last step (and the bar)."""
        for _ in self._it:
            pass

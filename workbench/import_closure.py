"""The source a stage depends on: its module's import closure inside the package, and a digest of it.

A stage's cache key hashes only the code that can change what the stage computes: the modules
of the package its module imports, transitively, and the package data files those modules
read. Editing an unrelated module (a docstring elsewhere) keeps every other stage cached.

Rules (read from the source with :mod:`ast`, nothing is imported):

- Every ``import`` statement counts, also those inside functions (lazy imports still run).
- ``from P import a``: when ``P.a`` is a module file it is the dependency, else ``P`` itself
  (its ``__init__``, which then defines ``a``). A package ``__init__`` that is only passed
  through on the way to a submodule is not part of the closure: what it re-exports is not used.
- A package data file (any non-Python file under the package root) belongs to a module's
  closure when the module's source holds a string constant equal to the file's name or to the
  name of the folder that holds it (``"presets.yaml"``, ``"generic_head"``).
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

__all__ = ["import_closure", "closure_digest"]


def _module_file(root: Path, package: str, name: str) -> Path | None:
    """The file of module ``name`` inside ``package`` (rooted at ``root``), or None."""
    if name != package and not name.startswith(package + "."):
        return None
    parts = name.split(".")[1:]
    base = root.joinpath(*parts) if parts else root
    for p in (base.with_suffix(".py") if parts else None, base / "__init__.py"):
        if p is not None and p.is_file():
            return p
    return None


def _module_name(root: Path, package: str, path: Path) -> tuple[str, bool]:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    is_pkg = parts[-1] == "__init__"
    if is_pkg:
        parts = parts[:-1]
    return ".".join([package, *parts]), is_pkg


def _dependencies(root: Path, package: str, path: Path, tree: ast.AST) -> set[Path]:
    """The package module files that the module at ``path`` imports directly."""
    name, is_pkg = _module_name(root, package, path)
    out: set[Path] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                f = _module_file(root, package, a.name)
                if f is not None:
                    out.add(f)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                here = name.split(".") if is_pkg else name.split(".")[:-1]
                here = here[: len(here) - (node.level - 1)]
                base = ".".join(here + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for a in node.names:
                f = _module_file(root, package, f"{base}.{a.name}")
                if f is None:
                    f = _module_file(root, package, base)
                if f is not None:
                    out.add(f)
    out.discard(path)
    return out


def _strings(tree: ast.AST) -> set[str]:
    return {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str) and len(n.value) < 256}


def _data_files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix not in (".py", ".pyc")
                  and "__pycache__" not in p.parts and not any(q.startswith(".") for q in p.relative_to(root).parts))


def import_closure(module: str, root: Path, package: str = "workbench") -> list[Path]:
    """Files the module ``module`` depends on inside ``package``: itself, the package modules it
    imports transitively, and the package data files they name (rules in the module docstring).

    Parameters
    ----------
    module : dotted module name, e.g. ``"workbench.stages.fit"``.
    root : the package's folder (holding its ``__init__.py``).
    package : the package's import name.

    Returns
    -------
    Sorted absolute paths; empty when ``module`` is not a module of the package.
    """
    root = Path(root).resolve()
    start = _module_file(root, package, module)
    if start is None:
        return []
    seen: set[Path] = set()
    strings: set[str] = set()
    todo = [start]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        tree = ast.parse(path.read_bytes(), filename=str(path))
        strings |= _strings(tree)
        todo.extend(_dependencies(root, package, path, tree) - seen)
    data = [p for p in _data_files(root) if p.name in strings or p.parent.name in strings]
    return sorted(seen | set(data))


def _file_sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@lru_cache(maxsize=None)
def _cached_digest(module: str, root: str, package: str) -> str:
    h = hashlib.sha256()
    for p in import_closure(module, Path(root), package):
        h.update(p.relative_to(Path(root).resolve()).as_posix().encode() + b"\0" + _file_sha(p).encode())
    return h.hexdigest()


def closure_digest(module: str, root: Path, package: str = "workbench", cache: bool = True) -> str:
    """SHA-256 over the relative paths and contents of :func:`import_closure` (memoised per
    process when ``cache``: the source does not change during a run)."""
    if not cache:
        return _cached_digest.__wrapped__(module, str(Path(root).resolve()), package)
    return _cached_digest(module, str(Path(root).resolve()), package)

"""The allowed imports between workbench's packages: the layers, top to bottom, and the few listed exceptions.

A node of the import graph is a subpackage of ``workbench`` (``calib``, ``stages``, ...) or a
top-level module (``cli``, ``pipeline``, ``config``, ...; ``workbench`` is the package's own
``__init__``). A node may import any node of a LOWER layer. It may not import one of its own
layer (sideways) or of a higher one (upward) unless :data:`EXCEPTIONS` lists that edge with its
reason, and the graph has no cycle at all. The rule keeps every package readable from its own
imports down: the domain packages (one concept each: calibration, landmarks, fitting, ...) build
on the core geometry, the file formats and the rig file, and never on the stages that drive
them. The domain itself is layered by what each concept is made of: triangulation and rendering
at its bottom; the landmark scheme and detection on triangulation (the multi-view check); the
generic head on the scheme (its card names its landmarks in it); calibration, fitting, dense
refinement, texture and expressions on those; synthetic rigs, made with all of them, on top.

``tests/test_layering.py`` checks the package's import graph against this table:
:func:`import_graph` reads every module with ``ast`` (every ``import`` statement, those inside
functions and ``if TYPE_CHECKING:`` blocks included, and every string constant that names a
workbench module, e.g. ``importlib.import_module("workbench.x")`` or a plugin list), and
:func:`violations` / :func:`cycles` say what breaks the rule.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("entry point", ("__main__",)),
    ("command line", ("cli",)),
    ("commands: read run folders, drive pipelines, make rig folders", ("commands", "capture")),
    ("viewer", ("viewer",)),
    ("stages", ("stages",)),
    ("pipeline runner", ("pipeline",)),
    ("run folders: ownership and locking", ("run_claim",)),
    ("pipeline configuration", ("config",)),
    ("the rig's capture files checked before work", ("input_checks",)),
    ("synthetic rigs: subjects, captures and landmark conventions made with the domain packages", ("synth",)),
    ("domain: calibration, fitting, dense refinement, texture, expressions, the report",
     ("calib", "expression", "fit", "refine", "report", "texture")),
    ("the generic head: its model card, builder and rig", ("generic",)),
    ("landmarks: the scheme, landmark files, detection and its multi-view check", ("landmarks",)),
    ("multi-view geometry and pictures: triangulation, ray-cast rendering", ("reconstruct", "render")),
    ("rig file", ("rig",)),
    ("file formats", ("io",)),
    ("foundation: errors, progress, version, this table", ("errors", "progress", "workbench", "layering", "import_closure")),
    ("core: geometry over arrays", ("core",)),
)
"""(layer name, nodes) from the top layer to the bottom one."""

EXCEPTIONS: dict[tuple[str, str], str] = {}
"""Edges (importer, imported) allowed although they go sideways or up, each with its reason."""

_MODULE_NAME = re.compile(r"[A-Za-z_]\w*(\.\w+)+")


def layer_of() -> dict[str, int]:
    """Node -> its layer's index in :data:`LAYERS` (0 = the top)."""
    return {node: i for i, (_, nodes) in enumerate(LAYERS) for node in nodes}


def node_of(module: str) -> str:
    """The graph node of a dotted module name: ``workbench.calib.dlt`` -> ``calib``, ``workbench`` -> ``workbench``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def module_names(package_dir: Path) -> dict[str, Path]:
    """Dotted module name -> file of every module under ``package_dir`` (a package named by its folder)."""
    package_dir = Path(package_dir)
    out = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = [package_dir.name, *path.relative_to(package_dir).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imported(node: ast.AST, module: str, is_package: bool, known: dict[str, Path]) -> list[str]:
    """The dotted modules one ``import`` / ``from ... import`` statement or string constant names."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom):
        if node.level:
            base = module.split(".")[: len(module.split(".")) - node.level + (1 if is_package else 0)]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        subs = [f"{source}.{a.name}" for a in node.names if f"{source}.{a.name}" in known]
        return subs if len(subs) == len(node.names) else [source, *subs]
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and _MODULE_NAME.fullmatch(node.value):
        return [node.value] if node.value in known else []
    return []


def import_graph(package_dir: Path) -> dict[tuple[str, str], list[str]]:
    """Edges ``(importer node, imported node) -> ["file:line module", ...]`` between different nodes.

    Every module under ``package_dir`` is parsed (not imported): ``import`` statements anywhere
    in it (module level, functions, ``TYPE_CHECKING`` blocks) and string constants that name one
    of its modules count.
    """
    package_dir = Path(package_dir)
    root = package_dir.name
    known = module_names(package_dir)
    edges: dict[tuple[str, str], list[str]] = {}
    for module, path in known.items():
        src = node_of(module)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            for target in _imported(node, module, path.name == "__init__.py", known):
                if target.split(".")[0] != root or node_of(target) == src:
                    continue
                site = f"{path.relative_to(package_dir.parent)}:{node.lineno} {target}"
                edges.setdefault((src, node_of(target)), []).append(site)
    return edges


def violations(edges, layers=LAYERS, exceptions=EXCEPTIONS) -> list[str]:
    """One line per edge that goes sideways or up without being listed, or touches a node no layer holds."""
    rank = {node: i for i, (_, nodes) in enumerate(layers) for node in nodes}
    out = []
    for (a, b), sites in sorted(edges.items()):
        if a not in rank or b not in rank:
            missing = ", ".join(n for n in (a, b) if n not in rank)
            out.append(f"{a} -> {b}: {missing} is in no layer of the table ({sites[0]})")
        elif rank[b] <= rank[a] and (a, b) not in exceptions:
            way = "sideways" if rank[a] == rank[b] else "upward"
            out.append(f"{a} -> {b}: {way} import, not in the table's exceptions ({'; '.join(sites)})")
    return out


def cycles(edges) -> list[list[str]]:
    """The graph's cycles as its strongly connected components of more than one node (Tarjan), sorted."""
    graph: dict[str, set[str]] = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)

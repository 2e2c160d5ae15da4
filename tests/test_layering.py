"""The package layering (workbench/layering.py) holds for the real import graph, and the checker can fail."""

from pathlib import Path

import workbench
from workbench.layering import EXCEPTIONS, LAYERS, cycles, import_graph, violations

PACKAGE = Path(workbench.__file__).resolve().parent


def _graph():
    return import_graph(PACKAGE)


def test_no_cycle_between_packages():
    found = cycles(_graph())
    assert not found, "import cycles between packages: " + "; ".join(" <-> ".join(c) for c in found)


def test_every_import_goes_down_the_layers_or_is_listed():
    bad = violations(_graph())
    assert not bad, "imports the layering does not allow:\n" + "\n".join(bad)


def test_every_listed_exception_is_still_used():
    edges = _graph()
    stale = [f"{a} -> {b}" for (a, b) in EXCEPTIONS if (a, b) not in edges]
    assert not stale, "exceptions no import needs any more (remove them from workbench/layering.py): " + ", ".join(stale)


def test_every_package_and_top_level_module_has_one_layer():
    nodes = [n for _, ns in LAYERS for n in ns]
    assert len(nodes) == len(set(nodes))
    present = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").is_file()}
    present |= {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"} | {"workbench"}
    assert present <= set(nodes), f"in no layer: {sorted(present - set(nodes))}"


# ------------------------------------------------------------------ the checker itself
TOY_LAYERS = (("top", ("app",)), ("middle", ("a", "b")), ("bottom", ("base",)))


def test_checker_catches_a_cycle_an_upward_and_a_sideways_import():
    edges = {("app", "a"): ["x"], ("a", "base"): ["x"], ("base", "app"): ["base.py:3 toy.app"], ("a", "b"): ["a.py:1 toy.b"]}
    assert cycles(edges) == [["a", "app", "base"]]
    bad = violations(edges, TOY_LAYERS, {})
    assert len(bad) == 2 and bad[0].startswith("a -> b: sideways") and bad[1].startswith("base -> app: upward")
    assert violations(edges, TOY_LAYERS, {("a", "b"): "why", ("base", "app"): "why"}) == []
    assert "in no layer" in violations({("app", "new"): ["app.py:1 toy.new"]}, TOY_LAYERS, {})[0]
    assert cycles({("app", "a"): ["x"], ("a", "base"): ["x"]}) == []


def test_graph_reads_imports_in_functions_relative_ones_and_module_name_strings(tmp_path):
    toy = tmp_path / "toy"
    for d in ("app", "a", "base"):
        (toy / d).mkdir(parents=True)
        (toy / d / "__init__.py").write_text("")
    (toy / "__init__.py").write_text("VERSION = 1\n")
    (toy / "app" / "main.py").write_text("import importlib\n\ndef run():\n    from toy.a import thing\n"
                                         "    return importlib.import_module('toy.base.util')\n")
    (toy / "a" / "thing.py").write_text("from ..base import util\nfrom . import other\nfrom toy import VERSION\n")
    (toy / "a" / "other.py").write_text("'''Docs naming toy.app.main are no import.'''\n")
    (toy / "base" / "util.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from toy.app import main\n")
    edges = import_graph(toy)
    assert set(edges) == {("app", "a"), ("app", "base"), ("a", "base"), ("a", "toy"), ("base", "app")}
    assert edges[("app", "base")] == ["toy/app/main.py:5 toy.base.util"]
    assert edges[("app", "a")] == ["toy/app/main.py:4 toy.a.thing"]
    assert cycles(edges) == [["a", "app", "base"]]

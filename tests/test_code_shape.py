"""The package's functions stay small enough for one reader: at most 80 lines and 8 parameters.

Longer functions are split into named steps, longer parameter lists become parameter objects
(the pydantic option models or frozen dataclasses); ``self``/``cls`` do not count.
"""

import ast
from pathlib import Path

import workbench

PACKAGE = Path(workbench.__file__).resolve().parent
MAX_LINES = 80
MAX_PARAMS = 8


def oversized(source: str, where: str) -> list[str]:
    """``file:line name (lines, params)`` of every function in ``source`` over the limits."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        a = node.args
        params = [*a.posonlyargs, *a.args, *a.kwonlyargs] + [x for x in (a.vararg, a.kwarg) if x is not None]
        if a.args and a.args[0].arg in ("self", "cls"):
            params = params[1:]
        lines = node.end_lineno - node.lineno + 1
        if lines > MAX_LINES or len(params) > MAX_PARAMS:
            out.append(f"{where}:{node.lineno} {node.name} ({lines} lines, {len(params)} parameters)")
    return out


def test_no_function_over_80_lines_or_8_parameters():
    bad = [b for p in sorted(PACKAGE.rglob("*.py")) for b in oversized(p.read_text(encoding="utf-8"), str(p.relative_to(PACKAGE.parent)))]
    assert not bad, "functions over the limits:\n" + "\n".join(bad)


def test_the_check_sees_long_functions_and_long_parameter_lists():
    long_body = "def f():\n" + "    x = 1\n" * MAX_LINES
    many = "def g(" + ", ".join(f"a{i}" for i in range(MAX_PARAMS + 1)) + "):\n    pass\n"
    method = "class C:\n    def m(self, " + ", ".join(f"a{i}" for i in range(MAX_PARAMS)) + "):\n        pass\n"
    assert [b.split()[1] for b in oversized(long_body + many + method, "toy.py")] == ["f", "g"]

"""Shape of the source: short functions, no private names imported across modules.

Functions are measured from ``def`` to their last line (docstring included).
"""

from __future__ import annotations

import ast
from pathlib import Path

import reachpark

ROOT = Path(reachpark.__file__).parent

#: Hard limit and soft limit of a function's length [lines].
MAX_LINES = 120
LONG_LINES = 80
#: Functions over the soft limit, in the whole package (measured).
MAX_LONG = 12
#: ... of them in planning/ and simulation/ (four numba kernels among them).
LONG_PLANNING_SIMULATION = 7
#: ... and everywhere else (control/ and reports/ today).
LONG_ELSEWHERE = 5
#: Private names imported across modules (none: a module that shares a name makes it public).
PRIVATE_IMPORTS: dict[str, set[str]] = {}


def _functions(tree: ast.AST) -> list[tuple[str, int]]:
    """``(qualified name, lines)`` of every function and method."""
    out: list[tuple[str, int]] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{prefix}{child.name}"
                out.append((name, child.end_lineno - child.lineno + 1))
                visit(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def _modules() -> list[tuple[str, ast.Module]]:
    return [
        (p.relative_to(ROOT).as_posix(), ast.parse(p.read_text(encoding="utf-8")))
        for p in sorted(ROOT.rglob("*.py"))
    ]


def _lengths() -> dict[str, int]:
    return {f"{rel}:{name}": n for rel, tree in _modules() for name, n in _functions(tree)}


def _in_planning_or_simulation(key: str) -> bool:
    return key.startswith(("planning/", "simulation/"))


def test_the_measure_counts_every_line_of_a_function():
    tree = ast.parse("class A:\n    def f(self):\n        x = 1\n\n        return x\n")
    assert _functions(tree) == [("A.f", 4)]


def test_no_function_over_the_hard_limit():
    lengths = _lengths()
    over = {k: n for k, n in lengths.items() if n > MAX_LINES}
    assert not over, f"functions over {MAX_LINES} lines: {over}"


def test_few_functions_over_the_soft_limit():
    long = sorted(((n, k) for k, n in _lengths().items() if n > LONG_LINES), reverse=True)
    print("\n".join(f"{n:4d}  {k}" for n, k in long))
    ps = [k for _, k in long if _in_planning_or_simulation(k)]
    rest = [k for _, k in long if not _in_planning_or_simulation(k)]
    assert len(ps) <= LONG_PLANNING_SIMULATION, ps
    assert len(rest) <= LONG_ELSEWHERE, rest
    assert len(long) <= MAX_LONG, long
    # studies/, cli/, config, scenario, world, frames and io: none at all.
    strict = ("studies/", "cli/", "config.py", "scenario.py", "world.py", "frames.py", "io.py")
    assert not [k for k in rest if k.startswith(strict)], rest


def test_no_private_name_imported_across_modules():
    found: dict[str, set[str]] = {}
    for rel, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("reachpark"):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        found.setdefault(rel, set()).add(alias.name)
    extra = {k: v - PRIVATE_IMPORTS.get(k, set()) for k, v in found.items()}
    extra = {k: v for k, v in extra.items() if v}
    assert not extra, f"private names imported from another module: {extra}"


#: Longest module in src/reachpark [lines], and the modules still over it (this set only
#: shrinks).
MAX_MODULE_LINES = 800
LONG_MODULES: set[str] = set()


def test_no_module_over_the_limit():
    lines = {
        p.relative_to(ROOT).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
        for p in ROOT.rglob("*.py")
    }
    over = {k for k, n in lines.items() if n > MAX_MODULE_LINES}
    assert over <= LONG_MODULES, (
        f"modules over {MAX_MODULE_LINES} lines: {sorted(over - LONG_MODULES)}"
    )
    assert over >= LONG_MODULES, f"no longer over the limit: {sorted(LONG_MODULES - over)}"

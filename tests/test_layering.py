"""Direction of imports: layers that point one way.

Every module of ``src/reachpark`` belongs to one layer of :data:`LAYERS` (the longest
dotted prefix decides). A module may import from its own layer and from the layers
below it; an import from a higher layer is an *upward import*. Imports inside
functions and under ``if TYPE_CHECKING:`` count like any other: a type named in a
signature is still a dependency.

The measures, over all modules (run this file as a script to print them)::

    python tests/test_layering.py

* upward imports: distinct (importer, imported module) pairs that point up; the ones
  left are listed in :data:`UPWARD`, and a new one fails the test;
* import circles: strongly connected components of the module graph (every import
  counted) with more than one module;
* function-local imports: ``import`` statements of ``reachpark`` modules inside a
  function body, a budget that only goes down.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import reachpark

ROOT = Path(reachpark.__file__).parent

#: Layers from the bottom up, each with the dotted prefixes (below ``reachpark``) of its
#: modules. The package root (``reachpark/__init__.py``, the lazy public API) is ``api``.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "base",
        (
            "errors",
            "_version",
            "atomic",
            "_validate",
            "config",
            "geometry",
            "interpolation",
            "metric_table",
            "registry",
            "plugins",
            "dataframe",
            "notices",
        ),
    ),
    (
        "configs",
        ("vehicle", "planning.config", "control.config", "control.registry", "simulation.config"),
    ),
    (
        "model",
        (
            "path",
            "lot",
            "distance_field",
            "world",
            "scenario",
            "presets",
            "tpcap",
            "limits",
            "paper_reference",
        ),
    ),
    ("planning", ("planning",)),
    ("control", ("control",)),
    ("simulation", ("simulation",)),
    ("api", ("", "frames", "io")),
    ("studies", ("studies",)),
    ("reports", ("reports",)),
    ("cli", ("cli",)),
)

#: Upward imports still in the tree, ``(importer, imported)``: this set only shrinks.
UPWARD: frozenset[tuple[str, str]] = frozenset(
    {
        ("planning.plan", "reports.plots"),
        ("planning.reachable", "reports.plots"),
        ("simulation.run", "reports.plots"),
    }
)

#: Import circles (strongly connected components of more than one module).
MAX_CIRCLES = 0
#: ``import`` statements of reachpark modules inside function bodies.
MAX_LOCAL_IMPORTS = 17


def module_name(path: Path) -> str:
    """Dotted name below ``reachpark`` of the module in ``path`` (``""`` for the root)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, tuple[Path, ast.Module]]:
    return {
        module_name(p): (p, ast.parse(p.read_text(encoding="utf-8")))
        for p in sorted(ROOT.rglob("*.py"))
    }


def _is_type_checking(test: ast.expr) -> bool:
    return "TYPE_CHECKING" in ast.unparse(test)


def _strip(dotted: str) -> str | None:
    """``reachpark.a.b`` -> ``a.b``; ``reachpark`` -> ``""``; anything else -> None."""
    if dotted == "reachpark":
        return ""
    if dotted.startswith("reachpark."):
        return dotted[len("reachpark.") :]
    return None


def _targets(node: ast.Import | ast.ImportFrom, here: str, is_pkg: bool, names: set[str]):
    """The reachpark modules an import statement loads (a name imported from a package
    that is a module of its own counts as that module)."""
    if isinstance(node, ast.Import):
        return [t for a in node.names if (t := _strip(a.name)) is not None]
    if node.level:
        base = ["reachpark", *here.split(".")] if here else ["reachpark"]
        if not is_pkg:
            base = base[:-1]
        base = base[: len(base) - (node.level - 1)]
        dotted = ".".join([*base, *([node.module] if node.module else [])])
    else:
        dotted = node.module or ""
    mod = _strip(dotted)
    if mod is None:
        return []
    out = []
    for alias in node.names:
        sub = f"{mod}.{alias.name}" if mod else alias.name
        out.append(sub if sub in names else mod)
    return out


def imports(modules: dict[str, tuple[Path, ast.Module]] | None = None):
    """``(importer, imported, where)`` of every reachpark import; ``where`` is
    ``"top"``, ``"function"`` or ``"type_checking"``."""
    modules = _modules() if modules is None else modules
    names = set(modules)
    found: list[tuple[str, str, str]] = []
    for here, (path, tree) in modules.items():
        is_pkg = path.name == "__init__.py"

        def visit(node: ast.AST, where: str, here: str = here, is_pkg: bool = is_pkg) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                    visit(child, "function" if where == "top" else where)
                elif isinstance(child, ast.If) and _is_type_checking(child.test):
                    for stmt in child.body:
                        visit(ast.Module(body=[stmt], type_ignores=[]), "type_checking")
                    for stmt in child.orelse:
                        visit(ast.Module(body=[stmt], type_ignores=[]), where)
                elif isinstance(child, ast.Import | ast.ImportFrom):
                    for target in _targets(child, here, is_pkg, names):
                        if target != here:
                            found.append((here, target, where))
                else:
                    visit(child, where)

        visit(tree, "top")
    return found


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS` of a module (the longest matching prefix wins)."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            matches = module == prefix or (prefix and module.startswith(prefix + "."))
            if matches and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    if best is None:
        raise KeyError(f"module reachpark.{module} is in no layer of LAYERS")
    return best


def upward_imports(found=None) -> set[tuple[str, str]]:
    """Distinct ``(importer, imported)`` pairs from a lower layer to a higher one."""
    found = imports() if found is None else found
    return {(a, b) for a, b, _ in found if layer_of(a) < layer_of(b)}


def circles(found=None) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), largest first."""
    found = imports() if found is None else found
    graph: dict[str, set[str]] = {}
    for a, b, _ in found:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def strongconnect(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    return sorted(out, key=len, reverse=True)


def local_imports() -> int:
    """Import statements of reachpark modules inside function bodies."""

    def count(node: ast.AST, in_function: bool) -> int:
        n = 0
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import | ast.ImportFrom):
                n += in_function and _is_reachpark(child)
            else:
                inner = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
                n += count(child, inner)
        return n

    return sum(count(tree, False) for _, tree in _modules().values())


def _is_reachpark(node: ast.Import | ast.ImportFrom) -> bool:
    if isinstance(node, ast.Import):
        return any(_strip(a.name) is not None for a in node.names)
    return bool(node.level) or _strip(node.module or "") is not None


# --- the measure itself, on small trees with a known answer ---------------------------


def _fake(sources: dict[str, str]):
    return {
        name: (ROOT / (name.replace(".", "/") or "__init__") / "x.py", ast.parse(src))
        for name, src in sources.items()
    }


def test_the_measure_sees_top_level_function_and_type_checking_imports():
    mods = _fake(
        {
            "errors": "",
            "lot": (
                "from typing import TYPE_CHECKING\n"
                "from reachpark.errors import E\n"
                "if TYPE_CHECKING:\n    from reachpark.planning.x import P\n"
                "def f():\n    from reachpark.reports import plots\n"
            ),
            "planning.x": "import reachpark.lot\n",
            "reports.plots": "",
        }
    )
    found = set(imports(mods))
    assert ("lot", "errors", "top") in found
    assert ("lot", "planning.x", "type_checking") in found
    assert ("lot", "reports.plots", "function") in found
    assert ("planning.x", "lot", "top") in found
    assert upward_imports(list(found)) == {("lot", "planning.x"), ("lot", "reports.plots")}
    assert circles(list(found)) == [["lot", "planning.x"]]


def test_every_module_is_in_a_layer():
    for name in _modules():
        layer_of(name)


# --- the budgets ----------------------------------------------------------------------


def test_no_new_upward_import():
    up = upward_imports()
    new = up - UPWARD
    assert not new, (
        "imports from a lower layer to a higher one (see LAYERS in tests/test_layering.py): "
        f"{sorted(new)}"
    )


def test_the_list_of_upward_imports_only_shrinks():
    gone = UPWARD - upward_imports()
    assert not gone, f"no longer upward, remove from UPWARD: {sorted(gone)}"


def test_import_circles_within_budget():
    found = circles()
    assert len(found) <= MAX_CIRCLES, found


def test_function_local_imports_within_budget():
    n = local_imports()
    assert n <= MAX_LOCAL_IMPORTS, f"{n} function-local imports > {MAX_LOCAL_IMPORTS}"


#: What runs: the modules that plan and close loops. ``reports`` draws and writes what
#: ``studies`` ran (issue 22: "Studies run, reports render").
RUNNERS = (
    "planning.pipeline",
    "planning.direct",
    "planning.registry",
    "simulation.run",
    "simulation.tracking",
)


def test_reports_render_and_studies_run():
    found = imports()
    runs = sorted({(a, b) for a, b, _ in found if a.startswith("reports") and b in RUNNERS})
    assert runs == [], f"reports import what runs: {runs}"
    draws = sorted(
        {(a, b) for a, b, _ in found if a.startswith("studies") and b.startswith("reports")}
    )
    assert draws == [], f"studies import reports: {draws}"


def test_scenario_loads_no_solver():
    """Loading a scenario imports no CasADi, DAQP, OSQP or numba."""
    code = (
        "import sys, reachpark.scenario as s\n"
        "s.load_scenario('7m-free')\n"
        "heavy = sorted(m for m in ('casadi', 'daqp', 'osqp', 'numba') if m in sys.modules)\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "", f"import reachpark.scenario loaded {out}"


def _report() -> str:
    found = imports()
    up = sorted(upward_imports(found))
    circ = circles(found)
    lines = [f"modules: {len(_modules())}", f"upward imports: {len(up)}"]
    lines += [f"  {a} -> {b}" for a, b in up]
    lines.append(f"import circles: {len(circ)} (sizes {[len(c) for c in circ]})")
    lines += [f"  {' '.join(c)}" for c in circ]
    lines.append(f"function-local imports: {local_imports()}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(_report())

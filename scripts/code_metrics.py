"""Counts that say how well the package is layered and how long its functions are.

Prints, for ``src/spreadsim``:

* import cycles between modules, counting the imports made for type checkers only
  (``if TYPE_CHECKING:``) and the lazy ones inside functions: the number of strongly
  connected groups of modules and the modules in them;
* imports that go up the layers of ``[tool.importlinter]`` in ``pyproject.toml``
  (again counting type-checking imports), which the layering contract would refuse;
* functions longer than 60 lines, functions with more than 7 parameters (``self`` and
  ``cls`` not counted), every ``Any`` in the annotations of function signatures (also
  inside ``dict[str, Any]``), and the parameters and returns typed plainly ``Any``.

Usage: ``python scripts/code_metrics.py [--json]``.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import tomllib
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "spreadsim"


def _strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative: the groups of modules that import each other in a circle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    groups: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.append(member)
                    if member == node:
                        break
                if len(group) > 1:
                    groups.append(sorted(group))
    return groups


def _layer_of(module: str, layers: list[list[str]]) -> int | None:
    best: tuple[int, int] | None = None
    for level, names in enumerate(layers):
        for name in names:
            if module == name or module.startswith(name + "."):
                if best is None or len(name) > best[1]:
                    best = (level, len(name))
    return None if best is None else best[0]


def _layers() -> list[list[str]]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    contracts = config["tool"]["importlinter"]["contracts"]
    layered = next(c for c in contracts if c["type"] == "layers")
    return [[part.strip() for part in level.replace(":", "|").split("|")] for level in layered["layers"]]


def import_metrics() -> dict[str, object]:
    """Cycles and upward imports in the module graph with type-checking imports counted."""
    sys.path.insert(0, str(ROOT / "src"))
    graph = grimp.build_graph(PACKAGE, include_external_packages=False, exclude_type_checking_imports=False)
    modules = graph.modules
    edges = {m: set(graph.find_modules_directly_imported_by(m)) & modules for m in modules}
    # a package's __init__ importing its own modules is not a cycle of its modules
    for module in modules:
        edges[module] = {m for m in edges[module] if not m.startswith(module + ".")}
    edges.pop(PACKAGE, None)
    for module in edges:
        edges[module].discard(PACKAGE)
    cycles = _strongly_connected(edges)
    layers = _layers()
    upward = []
    for importer, imported_set in edges.items():
        li = _layer_of(importer, layers)
        for imported in imported_set:
            lj = _layer_of(imported, layers)
            if li is not None and lj is not None and lj < li:
                upward.append(f"{importer} -> {imported}")
    return {
        "cycles": len(cycles),
        "modules_in_cycles": sum(len(c) for c in cycles),
        "cycle_groups": cycles,
        "upward_imports": len(upward),
        "upward": sorted(upward),
    }


def _annotation_has_any(node: ast.AST | None) -> int:
    if node is None:
        return 0
    return sum(
        1
        for sub in ast.walk(node)
        if (isinstance(sub, ast.Name) and sub.id == "Any")
        or (isinstance(sub, ast.Attribute) and sub.attr == "Any")
        or (isinstance(sub, ast.Constant) and isinstance(sub.value, str) and "Any" in sub.value.split("[")[0])
    )


def _is_bare_any(node: ast.AST | None) -> int:
    if isinstance(node, ast.Name) and node.id == "Any":
        return 1
    return int(isinstance(node, ast.Constant) and node.value == "Any")


def function_metrics() -> dict[str, object]:
    """Long functions, long parameter lists and ``Any`` in signatures."""
    long_functions, many_parameters = [], []
    any_count = bare_any_parameters = bare_any_returns = 0
    for path in sorted((ROOT / "src" / PACKAGE).rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        rel = path.relative_to(ROOT / "src").as_posix()
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            length = (node.end_lineno or node.lineno) - node.lineno + 1
            if length > 60:
                long_functions.append(f"{rel}:{node.name} ({length} lines)")
            args = node.args
            params = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
            params = [p for p in params if p not in ("self", "cls")]
            count = len(params) + (args.vararg is not None) + (args.kwarg is not None)
            if count > 7:
                many_parameters.append(f"{rel}:{node.name} ({count} parameters)")
            for a in args.posonlyargs + args.args + args.kwonlyargs:
                any_count += _annotation_has_any(a.annotation)
                bare_any_parameters += _is_bare_any(a.annotation)
            for a in (args.vararg, args.kwarg):
                if a is not None:
                    any_count += _annotation_has_any(a.annotation)
            any_count += _annotation_has_any(node.returns)
            bare_any_returns += _is_bare_any(node.returns)
    return {
        "functions_over_60_lines": len(long_functions),
        "functions_over_7_parameters": len(many_parameters),
        "any_in_signatures": any_count,
        "parameters_typed_any": bare_any_parameters,
        "returns_typed_any": bare_any_returns,
        "long_functions": long_functions,
        "many_parameters": many_parameters,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print every list, as JSON")
    parser.add_argument("--list", action="store_true", help="print the cycles and upward imports")
    args = parser.parse_args()
    metrics = {**import_metrics(), **function_metrics()}
    if args.json:
        print(json.dumps(metrics, indent=1))
        return
    for key in (
        "cycles",
        "modules_in_cycles",
        "upward_imports",
        "functions_over_60_lines",
        "functions_over_7_parameters",
        "any_in_signatures",
        "parameters_typed_any",
        "returns_typed_any",
    ):
        print(f"{key:30s} {metrics[key]}")
    if args.list:
        for group in metrics["cycle_groups"]:
            print("cycle:", " ".join(group))
        for edge in metrics["upward"]:
            print("up:", edge)


if __name__ == "__main__":
    main()

"""The modules of gutlab/ import each other without cycles.

A cycle is a design knot even when Python tolerates it: an import at call time, or one under
``if TYPE_CHECKING:``, still means each module needs the other. So every ``import`` and
``from ... import`` anywhere in a module counts, relative imports resolved, and the test names
the first cycle it finds.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[1] / "gutlab"


def module_name(path: Path) -> str:
    """``gutlab/explore/world.py`` -> ``gutlab.explore.world``; a package is its ``__init__``."""
    parts = list(path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_names(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """Every dotted name the module imports, anywhere in its body, relative ones resolved."""
    package = module if is_package else module.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                base = ".".join(base_parts[: len(base_parts) - (node.level - 1)])
                source = f"{base}.{node.module}" if node.module else base
            else:
                source = node.module or ""
            names.add(source)
            # ``from gutlab.explore import behaviour`` imports the module gutlab.explore.behaviour.
            names.update(f"{source}.{alias.name}" for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    """Module -> the gutlab modules it imports (an imported name maps to its defining module)."""
    files = {module_name(path): path for path in sorted(PACKAGE_ROOT.rglob("*.py"))}
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        targets = set()
        for name in imported_names(tree, module, path.name == "__init__.py"):
            # The longest prefix that is one of our modules: gutlab.tree.GameTree -> gutlab.tree.
            while name and name not in files:
                name = name.rpartition(".")[0]
            if name and name != module:
                targets.add(name)
        graph[module] = targets
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as a list of modules (first == last), or None: depth-first, three colours."""
    done: set[str] = set()
    path: list[str] = []
    on_path: set[str] = set()

    def visit(node: str) -> list[str] | None:
        path.append(node)
        on_path.add(node)
        for target in sorted(graph.get(node, ())):
            if target in on_path:
                return path[path.index(target) :] + [target]
            if target not in done:
                cycle = visit(target)
                if cycle:
                    return cycle
        path.pop()
        on_path.discard(node)
        done.add(node)
        return None

    for start in sorted(graph):
        if start not in done:
            cycle = visit(start)
            if cycle:
                return cycle
    return None


OUTSIDE_CYCLES: tuple[tuple[str, str], ...] = ()
"""Cycles among modules another branch owns (reported there); each pair's two edges are
left out of the graph until that branch removes them, and a pair that no longer forms a
cycle fails the test so the list only shrinks."""


def test_gutlab_modules_form_a_dag() -> None:
    graph = import_graph()
    for a, b in OUTSIDE_CYCLES:
        assert b in graph[a] and a in graph[b], f"{a} <-> {b} is gone: delete it from the list"
        graph[a].discard(b)
        graph[b].discard(a)
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_graph_sees_function_level_and_relative_imports() -> None:
    """The parser itself: an import inside a function and a relative import both count."""
    source = (
        "from . import world\n"
        "def later():\n"
        "    from gutlab.explore.navigation import Navigator\n"
    )
    tree = ast.parse(source)
    names = imported_names(tree, "gutlab.explore.behaviour", is_package=False)
    assert "gutlab.explore.world" in names
    assert "gutlab.explore.navigation.Navigator" in names


def test_find_cycle_names_the_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


SHORTEST_PATH_SOLVERS = {"shortest_path", "dijkstra", "bellman_ford", "johnson", "floyd_warshall"}
"""scipy.sparse.csgraph's shortest-path solvers: only gutlab/routes.py, the one planner."""


def test_only_the_route_planner_solves_shortest_paths() -> None:
    users = []
    for path in sorted(PACKAGE_ROOT.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "scipy.sparse.csgraph"
            ):
                if SHORTEST_PATH_SOLVERS & {alias.name for alias in node.names}:
                    users.append(module_name(path))
    assert users == ["gutlab.routes"]

"""The import graph of partflow: no method imports another method's parts, and no import cycle among the
sub-packages.

Every module under src/partflow is parsed with ``ast`` (imports inside functions count too); an import of
``partflow.a.b`` from a module of ``partflow.c`` is an edge ``c -> a`` between the sub-packages (a
top-level module such as ``partflow.cli`` is its own node). Imports of computed names (``cli.py``'s
``__import__`` of its command modules) are not seen.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import partflow

ROOT = Path(partflow.__file__).resolve().parent
METHODS = ("mppm", "cpm", "fv", "transport")
#: no method imports another method; the layers below the methods import none of them; and the case
#: layer (partflow.cases, which runs a method beside its baselines) is imported by no method
FORBIDDEN = ({(a, b) for a in METHODS for b in METHODS if a != b}
             | {(low, method) for low in ("mesh", "systems", "exact", "operators") for method in METHODS}
             | {(method, "cases") for method in METHODS})
# The laws shared by cpm and fv live in partflow.systems, the 1-D cases that run both in
# partflow.cases; no cycle is allowed.
ALLOWED_CYCLES: list[frozenset[str]] = []


def _module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(tree: ast.AST, module: str, is_package: bool) -> set[str]:
    """Absolute names of the modules (or packages) that ``module`` imports."""
    names = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            names.add(target)
            names.update(f"{target}.{alias.name}" for alias in node.names)
    return {name for name in names if name == "partflow" or name.startswith("partflow.")}


def _node(name: str) -> str | None:
    """The sub-package (or top-level module) of ``partflow.x...``: ``x``; None for ``partflow`` itself."""
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else None


def package_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Edges between partflow's sub-packages, from every module below ``root``."""
    known = {p.stem if p.is_file() else p.name for p in root.iterdir()
             if (p.is_dir() and (p / "__init__.py").exists()) or (p.suffix == ".py" and p.stem != "__init__")}
    graph: dict[str, set[str]] = {name: set() for name in known}
    for path in sorted(root.rglob("*.py")):
        module = _module_name(path, root)
        source = _node(module)
        if source is None:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for name in _imported(tree, module, path.name == "__init__.py"):
            target = _node(name)
            if target in known and target != source:
                graph[source].add(target)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The cycles of ``graph``: its strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[frozenset[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in sorted(graph.get(node, ())):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


def violations(graph: dict[str, set[str]]) -> list[str]:
    """Forbidden edges and cycles other than :data:`ALLOWED_CYCLES`, as sentences."""
    found = [f"partflow.{a} imports partflow.{b}" for a, b in sorted(FORBIDDEN) if b in graph.get(a, set())]
    found += [f"import cycle among {sorted(cycle)}" for cycle in strongly_connected(graph)
              if cycle not in ALLOWED_CYCLES]
    return found


def test_the_graph_sees_the_known_edges():
    graph = package_graph()
    assert {"mppm", "fv", "mesh", "cpm", "operators"} <= set(graph)
    assert "mesh" in graph["mppm"] and "mesh" in graph["fv"] and "operators" in graph["mppm"]


def test_no_method_imports_another_and_no_new_cycle():
    assert violations(package_graph()) == []


@pytest.mark.parametrize("edge, message", [
    (("fv", "mppm"), "partflow.fv imports partflow.mppm"),
    (("mppm", "fv"), "partflow.mppm imports partflow.fv"),
    (("mesh", "mppm"), "partflow.mesh imports partflow.mppm"),
    (("fv", "cpm"), "partflow.fv imports partflow.cpm"),
    (("systems", "cpm"), "partflow.systems imports partflow.cpm"),
])
def test_a_forbidden_edge_fails(edge, message):
    graph = package_graph()
    graph[edge[0]].add(edge[1])
    assert message in violations(graph)


def test_every_cycle_fails_the_cpm_fv_one_included():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert violations(graph) == ["import cycle among ['a', 'b', 'c']"]
    graph.update({"cpm": {"systems"}, "fv": {"systems"}, "systems": set()})
    assert violations(graph) == ["import cycle among ['a', 'b', 'c']"]
    graph["fv"].add("cpm")
    graph["cpm"].add("fv")
    assert violations(graph) == ["partflow.cpm imports partflow.fv", "partflow.fv imports partflow.cpm",
                                 "import cycle among ['a', 'b', 'c']", "import cycle among ['cpm', 'fv']"]


def test_relative_and_function_level_imports_are_seen(tmp_path):
    package = tmp_path / "partflow"
    (package / "alpha").mkdir(parents=True)
    (package / "beta").mkdir()
    (package / "__init__.py").write_text("")
    (package / "beta" / "__init__.py").write_text("")
    (package / "alpha" / "__init__.py").write_text("from ..beta import thing\n")
    (package / "alpha" / "late.py").write_text("def f():\n    import partflow.gamma\n")
    (package / "gamma.py").write_text("from .alpha import late\n")
    graph = package_graph(package)
    assert graph == {"alpha": {"beta", "gamma"}, "beta": set(), "gamma": {"alpha"}}
    assert violations(graph) == ["import cycle among ['alpha', 'gamma']"]

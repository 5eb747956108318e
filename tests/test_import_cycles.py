"""No import cycle among the project's modules.

The graph is built from the source (``ast``), not by importing: an edge ``a -> b`` for every
``import`` statement of module ``a`` naming module ``b``, wherever it stands (at the top, inside a
function or a ``try``). Two kinds of statement are left out:

- imports under ``if TYPE_CHECKING:`` (they never run; they exist to name types);
- the implicit import of a parent package: ``import pkg.sub`` runs ``pkg/__init__.py`` first, but
  that is Python's doing, not a dependency of the importer on ``pkg``'s contents. Likewise
  ``from pkg import sub`` where ``pkg/sub.py`` exists is an edge to ``pkg.sub`` only; ``from pkg
  import name`` of anything else is an edge to ``pkg`` itself.

So ``pkg/__init__.py`` importing its own submodules is no cycle, unless one of them imports a name
from the package back.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("segway_env", "baselines", "agents", "eval", "train", "sweep", "benchmarks")

Graph = dict[str, set[str]]


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement of ``tree`` outside ``if TYPE_CHECKING:`` blocks (their ``else`` kept)."""
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> Graph:
    """``{module: modules it imports}`` over the ``.py`` files of ``packages`` under ``root``."""
    files = {_module_name(p, root): p for pkg in packages for p in sorted((root / pkg).rglob("*.py"))}
    graph: Graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges: set[str] = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                edges |= {alias.name for alias in node.names if alias.name in files}
                continue
            base = node.module or ""
            if node.level:  # relative: ``from .x import y`` inside ``package``
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                target = f"{base}.{alias.name}"
                if target in files:
                    edges.add(target)
                elif base in files:
                    edges.add(base)
        edges.discard(name)
        graph[name] = edges
    return graph


def find_cycle(graph: Graph) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or ``None`` (depth-first search, sorted order)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_the_project_has_no_import_cycle() -> None:
    graph = import_graph()
    assert {"segway_env.env", "train.ars", "eval.cli"} <= graph.keys()  # the walk found the packages
    cycle = find_cycle(graph)
    assert cycle is None, (
        f"import cycle: {' -> '.join(cycle or [])}; move the shared code into a module both can import, "
        "or let the lower module take what it needs as an argument"
    )


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)


def test_the_check_finds_a_cycle_through_a_function_local_import(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "p/__init__.py": "",
            "p/a.py": "from p.b import f\n",
            "p/b.py": "def f():\n    from p import c\n",
            "p/c.py": "import p.a\n",
        },
    )
    assert find_cycle(import_graph(tmp_path, ("p",))) == ["p.a", "p.b", "p.c", "p.a"]


@pytest.mark.parametrize(
    ("sub", "cycle"),
    [
        ("from p import other\n", None),  # a sibling submodule, not the package
        ("from . import other\n", None),
        ("from p import VERSION\n", ["p", "p.sub", "p"]),  # a name of p/__init__.py: a real cycle
        ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from p import VERSION\n", None),
    ],
)
def test_package_init_importing_its_submodules(tmp_path: Path, sub: str, cycle: list[str] | None) -> None:
    _write(tmp_path, {"p/__init__.py": "from p.sub import X\nVERSION = 1\n", "p/sub.py": sub, "p/other.py": ""})
    assert find_cycle(import_graph(tmp_path, ("p",))) == cycle

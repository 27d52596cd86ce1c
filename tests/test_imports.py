"""The import graph of vgact: every module imports in a fresh interpreter, and no import cycle.

Edges are every ``import`` statement of a module (at the top or inside a function; not under
``if TYPE_CHECKING:``). Importing ``a.b.c`` runs ``a/__init__`` and ``a/b/__init__`` first, so it
is an edge to each of those packages too, except the importer's own packages (already running).
"""

from __future__ import annotations

import ast
import subprocess
import sys

import networkx as nx

from testutil import ROOT

PACKAGE = ROOT / "vgact"


def modules() -> dict[str, object]:
    """Module name -> its source path, for every module of the package."""
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """Every Import/ImportFrom node, and ``importlib.import_module("literal")`` as an Import, skipping
    ``if TYPE_CHECKING:`` bodies."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _type_checking(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            yield ast.Import(names=[ast.alias(name=node.args[0].value)])
        stack.extend(ast.iter_child_nodes(node))


def import_graph() -> nx.DiGraph:
    """The directed graph module -> module it imports (vgact modules only)."""
    mods = modules()
    g = nx.DiGraph()
    g.add_nodes_from(mods)
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = name if is_pkg else name.rpartition(".")[0]
        own = _ancestors(name)
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                while t and t not in mods and "." in t:  # `import a.b.c` reaches the deepest vgact module
                    t = t.rpartition(".")[0]
                if t in mods and t != name:
                    g.add_edge(name, t)
                    g.add_edges_from((name, a) for a in _ancestors(t) if a not in own and a != name)
    return g


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def test_the_graph_sees_real_edges():
    g = import_graph()
    assert g.has_edge("vgact.stages.areas", "vgact.workdir")
    assert g.has_edge("vgact.cli", "vgact.stages")  # `from .stages.x import` runs vgact/stages/__init__ first
    assert g.has_edge("vgact.cli", "vgact.pipeline")  # an import inside a function counts
    assert g.has_edge("vgact.stages.evaluate", "vgact.evaluation")
    assert len(g) > 60


def test_no_import_cycle():
    g = import_graph()
    cycles = sorted(nx.simple_cycles(g), key=len)
    assert not cycles, "import cycle: " + " -> ".join(cycles[0] + cycles[0][:1])


def test_every_module_imports_in_a_fresh_interpreter():
    names = [m for m in modules() if not m.endswith("__main__")]
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\n"
    r = subprocess.run([sys.executable, "-c", code, *names], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]

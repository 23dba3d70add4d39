"""The house rules, read from the source with the AST (issue 9).

* No import cycle between first-party modules, counting imports inside
  function bodies and the package ``__init__`` modules an import runs
  (``import a.b.c`` runs ``a/__init__`` and ``a/b/__init__``); ``sitl``
  imports nothing from ``missionplan``.
* No module over 500 lines, no function over 60 lines; numba kernels (a
  ``@njit`` / ``@jit`` decorator) are exempt, and nothing else is.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("missionplan", "sitl")
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 60
# module:function -> why it may be longer than MAX_FUNCTION_LINES (none: only numba kernels are exempt)
FUNCTION_EXEMPT: dict[str, str] = {}


def _modules(root: Path = ROOT, packages=PACKAGES) -> dict[str, Path]:
    out = {}
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _first_party(name: str, modules: dict) -> str | None:
    """The longest known module that ``name`` is or lies in."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def import_graph(modules: dict | None = None) -> nx.DiGraph:
    """module -> module for every first-party import, at any depth of the AST."""
    modules = MODULES if modules is None else modules
    g = nx.DiGraph()
    for module, path in modules.items():
        g.add_node(module)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(module, path, node)
                targets = [f"{base}.{a.name}" for a in node.names] + [base]
            for t in targets:
                dep = _first_party(t, modules)
                for d in _with_parents(dep, modules):
                    if d != module and not module.startswith(d + "."):
                        g.add_edge(module, d)
    return g


def _with_parents(dep: str | None, modules: dict) -> list[str]:
    """``dep`` and the packages above it: importing ``a.b.c`` runs ``a/__init__`` and ``a/b/__init__`` first.

    Edges to the importer's own parent packages are left out by the caller:
    those are already initialised (or initialising) when the importer runs.
    """
    out = []
    while dep:
        if dep in modules:
            out.append(dep)
        dep = dep.rpartition(".")[0]
    return out


def test_sitl_imports_nothing_from_missionplan():
    g = import_graph()
    bad = [(a, b) for a, b in g.edges if a.split(".")[0] == "sitl" and b.split(".")[0] == "missionplan"]
    assert bad == []


def test_no_import_cycle_counting_function_level_imports():
    cycles = list(nx.simple_cycles(import_graph()))
    assert cycles == []


def test_the_checker_sees_a_cycle_through_a_function_body(tmp_path):
    """A planted cycle (one side inside a function, one relative) is found; the real graph is read."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("def f():\n    from . import b\n    return b\n")
    (tmp_path / "pkg" / "b.py").write_text("import pkg.a\n")
    (tmp_path / "pkg" / "c.py").write_text("x = 1\n")
    g = import_graph(_modules(tmp_path, ("pkg",)))
    assert [sorted(c) for c in nx.simple_cycles(g)] == [["pkg.a", "pkg.b"]]
    assert "pkg.c" in g and g.degree("pkg.c") == 0
    real = import_graph()
    assert real.has_edge("missionplan.cli.build", "missionplan.planning.planner")  # imported inside build()
    assert real.number_of_edges() > 100


def test_the_checker_sees_a_cycle_through_a_parent_package_init(tmp_path):
    """Importing ``pkg.x.leaf`` runs ``pkg/x/__init__``, whose imports close the cycle."""
    (tmp_path / "pkg" / "x").mkdir(parents=True)
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "x" / "__init__.py").write_text("from .heavy import h\n")
    (tmp_path / "pkg" / "x" / "heavy.py").write_text("from pkg.y import y\nh = 1\n")
    (tmp_path / "pkg" / "x" / "leaf.py").write_text("leaf = 1\n")
    (tmp_path / "pkg" / "y.py").write_text("from pkg.x.leaf import leaf\ny = leaf\n")
    g = import_graph(_modules(tmp_path, ("pkg",)))
    assert g.has_edge("pkg.y", "pkg.x") and g.has_edge("pkg.y", "pkg.x.leaf")
    assert not g.has_edge("pkg.x.heavy", "pkg.x")  # its own package: already running when heavy is imported
    assert [sorted(c) for c in nx.simple_cycles(g)] == [["pkg.x", "pkg.x.heavy", "pkg.y"]]


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _is_numba_kernel(fn: ast.AST) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = ast.unparse(target)
        if name.split(".")[-1] in ("njit", "jit", "vectorize", "guvectorize"):
            return True
    return False


def test_no_module_over_500_lines():
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert long == {}


def test_no_function_over_60_lines():
    long = {}
    for module, path in MODULES.items():
        for fn in _functions(ast.parse(path.read_text(), str(path))):
            n = fn.end_lineno - fn.lineno + 1
            key = f"{module}:{fn.name}"
            if n > MAX_FUNCTION_LINES and not _is_numba_kernel(fn) and key not in FUNCTION_EXEMPT:
                long[key] = n
    assert long == {}


def test_function_level_first_party_imports_say_why():
    """A first-party import inside a function is for a heavy or optional stack, with the reason on its line."""
    bare = []
    for module, path in MODULES.items():
        lines = path.read_text().splitlines()
        for fn in _functions(ast.parse(path.read_text(), str(path))):
            for node in ast.walk(fn):
                if not isinstance(node, (ast.Import, ast.ImportFrom)):
                    continue
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [_resolve(module, path, node)]
                if any(_first_party(n, MODULES) for n in names) and "#" not in lines[node.lineno - 1]:
                    bare.append(f"{module}:{node.lineno}")
    assert sorted(set(bare)) == []

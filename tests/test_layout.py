"""The package's module graph keeps the design its docstrings state.

Each room (a subpackage or a top-level module) may import only the rooms below it
in ``RANK`` and itself (the order of ``fem_hopper/__init__.py``'s Layout list);
the explicit import graph has no cycle; internal imports are at module level
(none hidden inside functions), but for the command line's, which imports each
command's module when that command runs so that ``fem-hopper --help`` and
``check`` start at once; no ``import *``; every subpackage says in its docstring
what lives there and what it may import; the top level holds only the entry
points. The graph is read from the source with ``ast``, so a new upward import
fails here before anyone has to notice it.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import fem_hopper

PACKAGE = Path(fem_hopper.__file__).resolve().parent
RANK = {"errors": 0, "state": 0, "material": 0, "starters": 0, "case": 1, "solver": 1, "post": 1,
        "theory": 2, "model1d": 3, "wedge": 3, "admission": 4, "run": 5, "output": 6,
        "checks": 7, "session": 8, "studies": 9, "verify": 10, "cli": 11, "__main__": 12,
        "__init__": 13}
# the top level's modules: the entry points, the exceptions and the State (the
# command line is a room of its own, one module a command)
TOP_LEVEL = {"__init__", "__main__", "admission", "run", "session", "errors", "state"}


def _modules():
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        name = ".".join(["fem_hopper"] + (parts[:-1] if is_pkg else parts))
        out[name] = (path, is_pkg)
    return out


MODULES = _modules()
# the modules whose imports may wait until they are needed: the command line's room
# (each command's module when that command runs, and in ``check`` the mesh reader,
# which loads scikit-fem) and the package's heavy exports (PEP 562)
LAZY = {"fem_hopper"} | {name for name in MODULES if name.startswith("fem_hopper.cli")}


def _room(name):
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(name):
    """[(imported module, line, inside a function)] of one module's fem_hopper imports."""
    path, is_pkg = MODULES[name]
    tree = ast.parse(path.read_text())
    package = name if is_pkg else name.rsplit(".", 1)[0]
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - (child.level - 1)]
                    mod = ".".join(base + ([child.module] if child.module else []))
                else:
                    mod = child.module or ""
                if mod == "fem_hopper" or mod.startswith("fem_hopper."):
                    for alias in child.names:
                        if alias.name == "*":
                            found.append(("*", child.lineno, inner))
                        sub = f"{mod}.{alias.name}"
                        found.append((sub if sub in MODULES else mod, child.lineno, inner))
            elif isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.startswith("fem_hopper"):
                        found.append((alias.name, child.lineno, inner))
            visit(child, inner)

    visit(tree, False)
    return found


EDGES = {name: _imports(name) for name in MODULES}


def test_every_room_has_a_rank():
    assert {_room(n) for n in MODULES} <= set(RANK)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_upward_import(name):
    room = _room(name)
    for target, line, _ in EDGES[name]:
        other = _room(target)
        assert other == room or RANK[other] < RANK[room], (
            f"{name}:{line} imports {target} ({other}, rank {RANK[other]}) from {room} "
            f"(rank {RANK[room]})")


@pytest.mark.parametrize("name", sorted(MODULES))
def test_internal_imports_at_module_level_and_named(name):
    for target, line, inner in EDGES[name]:
        assert target != "*", f"{name}:{line}: import *"
        assert not inner or name in LAZY, f"{name}:{line} imports {target} inside a function"


def test_the_top_level_holds_only_the_entry_points():
    top = {p.stem for p in PACKAGE.glob("*.py")}
    assert top == TOP_LEVEL, f"move into a subpackage: {sorted(top - TOP_LEVEL)}"


def test_the_import_graph_has_no_cycle():
    graph = {n: {t for t, _, _ in EDGES[n] if t in MODULES and t != n} for n in MODULES}
    state = {}

    def visit(n, path):
        state[n] = "open"
        for m in graph[n]:
            if state.get(m) == "open":
                raise AssertionError("import cycle: " + " -> ".join(path + [n, m]))
            if m not in state:
                visit(m, path + [n])
        state[n] = "done"

    for n in graph:
        if n not in state:
            visit(n, [])


def test_a_planted_upward_import_is_caught(tmp_path, monkeypatch):
    # the check itself must be able to fail: a case.py that imports the driver
    fake = tmp_path / "case.py"
    fake.write_text("from .run import run\n")
    monkeypatch.setitem(MODULES, "fem_hopper.case", (fake, False))
    edges = _imports("fem_hopper.case")
    assert edges == [("fem_hopper.run", 1, False)]
    assert RANK[_room(edges[0][0])] > RANK["case"]


@pytest.mark.parametrize("name", sorted(n for n, (_, pkg) in MODULES.items()
                                        if pkg and n != "fem_hopper"))
def test_each_subpackage_says_what_lives_there(name):
    doc = ast.get_docstring(ast.parse(MODULES[name][0].read_text())) or ""
    assert "Lives here" in doc and "May import" in doc, name


def test_the_solvers_functions_are_short():
    """The solver is read by whoever changes it: no function of it over 60 lines
    (docstring included)."""
    for name, (path, _) in MODULES.items():
        if not name.startswith("fem_hopper.solver"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                assert length <= 60, f"{name}.{node.name}: {length} lines"


def test_the_check_command_loads_no_heavy_library():
    """`fem-hopper check` answers from the case alone: importing its module loads none
    of SciPy, scikit-fem, matplotlib, meshio or PyVista (SciPy's optimisers alone cost
    0.4 s to import here), so that the command stays quick; a dependency one of them
    brings in at module level fails this."""
    code = ("import sys, fem_hopper.cli.check; print(sorted(m for m in sys.modules if "
            "m.split('.')[0] in ('scipy', 'skfem', 'matplotlib', 'meshio', 'pyvista')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out

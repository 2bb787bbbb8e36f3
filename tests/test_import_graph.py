"""The import graph of kejia_bt and sim: no cycles, and kejia_bt (its CLI too) imports nothing from sim.

Every ``.py`` file is parsed (nothing is imported). Module-level and function-level imports count
alike; imports under ``if TYPE_CHECKING:`` do not. Relative imports are resolved; ``import a.b``
and ``from a import b`` go to the deepest module of the two packages that the name reaches
(``import sim`` is an import of ``sim/__init__.py``), and ``from a import b`` to ``a`` too (its
``__init__`` runs first). The logic is that of the project's ``import_cycles.py`` tool (kept in
the shared tools folder, which a checkout may lack), with the TYPE_CHECKING rule applied per
import statement.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

from kejia_bt import graphs

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("kejia_bt", "sim")


@dataclass(frozen=True)
class Import:
    source: str  # the importing module
    target: str  # the dotted name as written (relative imports resolved)
    file: Path
    line: int

    def where(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def module_name(file: Path) -> str:
    parts = list(file.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def modules() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for package in PACKAGES:
        for file in sorted((ROOT / package).rglob("*.py")):
            found[module_name(file)] = file
    return found


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _statements(node: ast.AST):
    """Every import statement under ``node`` except those in the body of ``if TYPE_CHECKING:``."""
    children = node.orelse if isinstance(node, ast.If) and _is_type_checking(node.test) else ast.iter_child_nodes(node)
    for child in children:
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child
        else:
            yield from _statements(child)


def imports_of(module: str, file: Path) -> list[Import]:
    tree = ast.parse(file.read_text(encoding="utf-8"), filename=str(file))
    package = module if file.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for stmt in _statements(tree):
        if isinstance(stmt, ast.Import):
            names = [alias.name for alias in stmt.names]
        else:
            base = stmt.module or ""
            if stmt.level:
                up = package.split(".")
                up = up[: len(up) - stmt.level + 1]
                base = ".".join(up + ([base] if base else []))
            names = [base, *(f"{base}.{alias.name}" for alias in stmt.names if alias.name != "*")]
        found.extend(Import(module, name, file, stmt.lineno) for name in names if name)
    return found


def resolve(name: str, known: dict[str, Path]) -> str | None:
    """The deepest known module that ``name`` reaches (``a.b.C`` -> ``a.b``), or None."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def graph() -> tuple[dict[str, dict[str, Import]], list[Import]]:
    """module -> {imported module: the first import statement}, and every import statement."""
    known = modules()
    edges: dict[str, dict[str, Import]] = {m: {} for m in known}
    every: list[Import] = []
    for module, file in known.items():
        for imp in imports_of(module, file):
            every.append(imp)
            target = resolve(imp.target, known)
            if target is not None and target != module:
                edges[module].setdefault(target, imp)
    return edges, every


def strongly_connected(edges: dict[str, dict[str, Import]]) -> list[list[str]]:
    """The import cycles: components of more than one module (kejia_bt.graphs' Tarjan)."""
    return [sorted(c) for c in graphs.strongly_connected(edges) if len(c) > 1]


def a_cycle(component: list[str], edges: dict[str, dict[str, Import]]) -> list[Import]:
    """One shortest cycle through the component's first module, as the import statements along it."""
    members = set(component)
    start = component[0]
    came: dict[str, Import] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w, imp in sorted(edges[v].items()):
                if w not in members:
                    continue
                if w == start:
                    path = [imp]
                    while path[0].source != start:
                        path.insert(0, came[path[0].source])
                    return path
                if w not in came:
                    came[w] = imp
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"no cycle through {start}")  # a component always has one


def describe(component: list[str], edges: dict[str, dict[str, Import]]) -> str:
    hops = a_cycle(component, edges)
    path = " -> ".join(f"{h.source} ({h.where()})" for h in hops) + f" -> {hops[0].source}"
    return f"cycle among {', '.join(component)}: {path}"


def test_the_walk_resolves_imports_as_python_does(tmp_path):
    """The rules themselves: relative imports, TYPE_CHECKING, function-level imports, packages."""
    code = (
        "from __future__ import annotations\n"
        "import typing\n"
        "from typing import TYPE_CHECKING\n"
        "from . import sibling\n"
        "from ..other import thing\n"
        "import sim\n"
        "if TYPE_CHECKING:\n"
        "    from kejia_bt.executive import Executive\n"
        "else:\n"
        "    import kejia_bt.events\n"
        "if typing.TYPE_CHECKING:\n"
        "    import kejia_bt.world\n"
        "def later():\n"
        "    from kejia_bt.navigation.occupancy import OccupancyMap\n"
    )
    fake = tmp_path / "probe.py"  # read as if it were kejia_bt/bt/probe.py
    fake.write_text(code)
    targets = {i.target: i.line for i in imports_of("kejia_bt.bt.probe", fake)}
    assert "kejia_bt.bt.sibling" in targets and "kejia_bt.bt" in targets  # from . import sibling
    assert "kejia_bt.other.thing" in targets  # from ..other import thing
    assert targets["sim"] == 6
    assert "kejia_bt.events" in targets and "kejia_bt.navigation.occupancy.OccupancyMap" in targets
    assert "kejia_bt.executive" not in targets and "kejia_bt.world" not in targets
    known = modules()
    assert resolve("sim", known) == "sim" and resolve("kejia_bt.navigation.occupancy.OccupancyMap", known) == "kejia_bt.navigation.occupancy"
    loop = {"a": {"b": Import("a", "b", fake, 1)}, "b": {"a": Import("b", "a", fake, 2)}, "c": {}}
    assert strongly_connected(loop) == [["a", "b"]]


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle(package):
    edges, _ = graph()
    cycles = [c for c in strongly_connected(edges) if any(m == package or m.startswith(package + ".") for m in c)]
    for component in cycles:
        print(describe(component, edges))
    assert not cycles, f"{len(cycles)} import cycle(s) in {package}:\n" + "\n".join(describe(c, edges) for c in cycles)


def _from_sim(prefix: str) -> list[str]:
    _, every = graph()
    found: dict[str, str] = {}  # one line per import statement (``from a import b`` is a and a.b)
    for i in every:
        if (i.source == prefix or i.source.startswith(prefix + ".")) and (i.target == "sim" or i.target.startswith("sim.")):
            found.setdefault(i.where(), f"{i.where()}: {i.source} imports {i.target}")
    return list(found.values())


def test_kejia_bt_imports_nothing_from_sim():
    bad = _from_sim("kejia_bt")
    assert not bad, "kejia_bt must not import sim (not even inside a function):\n" + "\n".join(bad)


def test_the_cli_imports_nothing_from_sim():
    bad = _from_sim("kejia_bt.cli")
    assert not bad, "kejia_bt.cli must not import sim; sim's commands come in as plugins:\n" + "\n".join(bad)

"""The package's layers are a contract: who may import whom (docs/architecture.md).

Every import statement of every module counts, also those inside functions
(a lazy import is still a dependency). A *unit* is a subpackage (``core``,
``sph``, ...) or a top-level module (``simulation``, ``cli``, ...).
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

import sphvortex

ROOT = Path(sphvortex.__file__).parent
METHODS = ("meanfield", "sph", "vortex")
RUN_CONTROL = ("simulation", "prepare", "api", "cli", "post")


def module_imports(root: Path, package: str = "sphvortex") -> dict[str, set[str]]:
    """Dotted module name -> the modules of ``package`` it imports (anywhere in its code)."""
    graph: dict[str, set[str]] = {}
    for path in sorted(root.rglob("*.py")):
        parts = (package, *path.relative_to(root).with_suffix("").parts)
        is_init = parts[-1] == "__init__"
        name = ".".join(parts[:-1] if is_init else parts)
        pkg = name if is_init else name.rpartition(".")[0]
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    target = ".".join([*base, *([node.module] if node.module else [])])
                else:
                    target = node.module or ""
                # ``from p import x``: x is a module of p, or a name p defines
                # (resolve() keeps the longest prefix that is a module)
                found |= {f"{target}.{a.name}" for a in node.names}
        graph[name] = {m for m in found if m == package or m.startswith(package + ".")}
    return graph


def resolve(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Map each imported name to the module that holds it (``pkg.mod.name`` -> ``pkg.mod``)."""
    out = {}
    for mod, deps in graph.items():
        real = set()
        for d in deps:
            while d not in graph and "." in d:
                d = d.rpartition(".")[0]
            if d != mod:
                real.add(d)
        out[mod] = real
    return out


def unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def unit_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    units: dict[str, set[str]] = defaultdict(set)
    for mod, deps in graph.items():
        units[unit(mod)] |= {unit(d) for d in deps if unit(d) != unit(mod)}
        units.setdefault(unit(mod), set())
    return dict(units)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _not_package_inits(graph):
    """Module graph without the edges into a package's ``__init__`` re-exports.

    ``sph/__init__`` gathers the names of ``sph/scheme`` for ``sv.sph``; an
    import of ``sphvortex.sph`` is then a dependency on the package, not a
    cycle of modules.
    """
    packages = {m for m in graph if (ROOT.parent / Path(*m.split("."))).is_dir()}
    return {m: {d for d in deps if d not in packages} for m, deps in graph.items()}


GRAPH = resolve(module_imports(ROOT))
UNITS = unit_graph(GRAPH)


def test_the_walk_sees_the_known_imports():
    # a guard against a walk that finds nothing, which would pass every rule below
    assert "sphvortex.core.kernels" in GRAPH["sphvortex.sph.scheme"]
    assert {"core", "sph", "vortex"} <= UNITS["cases"]
    assert UNITS["__main__"] == {"cli"}


def test_no_cycle_between_packages_or_top_level_modules():
    assert cycles(UNITS) == []


def test_no_cycle_between_modules():
    assert cycles(_not_package_inits(GRAPH)) == []


def test_core_imports_no_method_and_nothing_above_it():
    above = {*METHODS, "cases", "config", "io", *RUN_CONTROL}
    assert UNITS["core"] & above == set()


@pytest.mark.parametrize("method", METHODS)
def test_a_method_imports_no_other_method_nor_a_case(method):
    others = set(METHODS) - {method}
    assert UNITS[method] & (others | {"cases", *RUN_CONTROL}) == set()


def test_cases_import_no_run_control_nor_post_processing():
    assert UNITS["cases"] & set(RUN_CONTROL) == set()


def test_nothing_below_the_command_line_imports_it():
    assert sorted(u for u, deps in UNITS.items() if "cli" in deps) == ["__main__"]


def test_the_checks_find_a_cycle_and_a_forbidden_import(tmp_path):
    """The contract's checks can fail: a made-up tree with both faults."""
    pkg = tmp_path / "sphvortex"
    for sub in ("core", "sph"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "core" / "a.py").write_text("def f():\n    from ..sph import b\n")
    (pkg / "sph" / "b.py").write_text("from ..core.a import f\n")
    graph = resolve(module_imports(pkg))
    units = unit_graph(graph)
    assert cycles(units) == [["core", "sph"]]
    assert cycles(graph) == [["sphvortex.core.a", "sphvortex.sph.b"]]
    assert "sph" in units["core"]

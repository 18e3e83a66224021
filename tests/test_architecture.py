"""The layers of docs/architecture.md, checked on the source: who may import whom.

Every module's imports are read with ``ast`` (module-level and function-level alike, since a
function-level import is still a dependency, only a hidden one) and resolved to the project's
own modules. Rules:

- ``optimizers`` imports neither ``tethernet_gym`` nor ``benchmarks`` (pure optimisation);
- ``tethernet_gym`` never imports ``benchmarks`` or ``studies``; ``benchmarks`` never imports
  ``studies`` (the suite does not know the studies that use it);
- no import cycle among the modules.

An import of ``a.b.c`` is an edge to the module ``a.b.c`` only (not to the packages ``a`` and
``a.b`` it implicitly initialises), as import-linter counts it: otherwise every subpackage
would form a cycle with its own ``__init__``.
"""

from __future__ import annotations

import ast
import re
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tethernet_gym", "optimizers", "benchmarks", "studies")

#: Cycles that other branches are removing (issue 11); each entry is the set of modules of one
#: strongly connected component. Remove an entry once its cycle is gone (the test warns).
KNOWN_CYCLES: dict[frozenset[str], str] = {}


def project_modules(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of ``packages`` under ``root``."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is a project module, or None (a third party)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        candidate = ".".join(parts[:n])
        if candidate in modules:
            return candidate
    return None


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Project modules that ``module`` imports anywhere in its source (relative ones resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            # ``from pkg import sub`` imports the submodule when there is one
            names = [f"{stem}.{alias.name}" for alias in node.names] or [stem]
            names = [n if _resolve(n, modules) == n else stem for n in names]
        else:
            continue
        for name in names:
            target = _resolve(name, modules)
            if target is not None and target != module:
                found.add(target)
    return found


def import_graph(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> dict[str, set[str]]:
    modules = project_modules(root, packages)
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (a closed path ``[a, b, ..., a]``) per strongly connected component of more than
    one module, by Tarjan's algorithm (twenty lines; not worth a dependency on networkx)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_path_through(sorted(c), graph, c) for c in components]


def _path_through(members: list[str], graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A shortest closed path from the component's first module back to itself (BFS)."""
    start = members[0]
    parents: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & component):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return [*reversed(path), start]
                if w not in parents:
                    parents[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"no cycle through {start}")  # unreachable for a component


def _violations(graph: dict[str, set[str]], source: str, forbidden: tuple[str, ...]) -> list[str]:
    return sorted(
        f"{m} imports {t}"
        for m, targets in graph.items()
        if m == source or m.startswith(source + ".")
        for t in targets
        if t.split(".")[0] in forbidden
    )


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph()


def test_optimizers_know_nothing_of_the_net_or_the_benchmark(graph):
    """Fails, naming the import, if any module of optimizers/ imports tethernet_gym or
    benchmarks (at module level or inside a function)."""
    assert any(m.startswith("optimizers.") for m in graph)
    assert _violations(graph, "optimizers", ("tethernet_gym", "benchmarks", "studies")) == []


def test_the_simulator_knows_nothing_of_the_benchmark(graph):
    """Fails if tethernet_gym/ imports benchmarks or studies, or benchmarks/ imports studies."""
    assert _violations(graph, "tethernet_gym", ("benchmarks", "studies")) == []
    assert _violations(graph, "benchmarks", ("studies",)) == []


def test_no_import_cycle(graph):
    """Fails with the cycle found (``a -> b -> a``) unless it is a known one being removed."""
    found = cycles(graph)
    unknown = [c for c in found if frozenset(c) not in KNOWN_CYCLES]
    assert unknown == [], "import cycles: " + "; ".join(" -> ".join(c) for c in unknown)
    gone = set(KNOWN_CYCLES) - {frozenset(c) for c in found}
    for component in gone:
        warnings.warn(
            f"known cycle {sorted(component)} is gone: remove it from KNOWN_CYCLES", stacklevel=1
        )


def _scripts(package: str) -> set[str]:
    """Modules of ``package`` run as ``python -m``: a ``__main__`` guard or a ``__main__.py``."""
    found = set()
    for path in sorted((ROOT / package).rglob("*.py")):
        rel = path.relative_to(ROOT / package)
        if path.name == "__main__.py":
            found.add(".".join(rel.parent.parts) or "__main__")
        elif 'if __name__ == "__main__"' in path.read_text():
            found.add(".".join(rel.with_suffix("").parts))
    return found


def test_the_suite_holds_no_study_scripts():
    """benchmarks/ runs only as ``tethernet-bench`` (``benchmarks.cli``, ``python -m
    benchmarks``); fails, naming it, if a one-off script lands there instead of in studies/."""
    assert _scripts("benchmarks") == {"__main__", "cli"}


def test_every_study_script_is_in_the_install_check():
    """.ci/install_writes.sh runs every study script from a non-editable install with --out;
    fails naming a study that the check would not run (a new one added without its line)."""
    text = (ROOT / ".ci" / "install_writes.sh").read_text()
    listed = set(re.findall(r"^(?:\[.*\] \|\| )?(?:run|verdict) (\w+)", text, re.MULTILINE))
    assert _scripts("studies") - listed == set()
    assert listed - _scripts("studies") == set()


# -- the checker itself, on made-up sources: it must see what the rules are about ------------
def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_checker_sees_function_level_and_relative_imports(tmp_path):
    """A cycle hidden behind a function-level relative import must be found, with its path;
    a from-import of a name (not a submodule) is an edge to the package."""
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.a import f\n",
            "pkg/a.py": "def f():\n    from . import b\n    return b\n",
            "pkg/b.py": "import numpy\nfrom pkg.a import f\n",
            "pkg/c.py": "from pkg import f\n",
            "other/__init__.py": "",
            "other/d.py": "def g():\n    import pkg.c\n",
        },
    )
    g = import_graph(tmp_path, ("pkg", "other"))
    assert g["pkg.a"] == {"pkg.b"}
    assert g["pkg.b"] == {"pkg.a"}
    assert g["pkg.c"] == {"pkg"}
    assert g["other.d"] == {"pkg.c"}
    assert cycles(g) == [["pkg.a", "pkg.b", "pkg.a"]]
    assert _violations(g, "other", ("pkg",)) == ["other.d imports pkg.c"]


def test_checker_reports_a_longer_cycle_and_passes_a_tree():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []

"""Every module-level import of the installed packages is a core dependency.

A function-level import may keep an optional dependency optional (it names its extra); a
module-level one runs on every import, so it must come with ``pip install tethernet-gym``.
Fails naming the module and the distribution if one is missing from pyproject.toml's
``dependencies`` (``tethernet-bench report`` imported statsmodels, then only in an extra, and
failed on the README's quick start).
"""

import ast
import importlib.metadata
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tethernet_gym", "optimizers", "benchmarks")


def _module_level_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in tree.body:  # module level only: not inside functions, classes or try blocks
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _core_distributions() -> set[str]:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return {re.split(r"[<>=\[;\s]", d, maxsplit=1)[0].lower().replace("_", "-") for d in deps}


def test_module_level_imports_are_core_dependencies():
    core = _core_distributions()
    dists = importlib.metadata.packages_distributions()
    missing = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            for name in _module_level_imports(path):
                if name in sys.stdlib_module_names or name in PACKAGES or name == "__future__":
                    continue
                owners = {d.lower().replace("_", "-") for d in dists.get(name, [name])}
                if not owners & core:
                    missing.append(f"{path.relative_to(ROOT)}: {name} ({', '.join(owners)})")
    assert not missing, "module-level imports outside the core dependencies:\n" + "\n".join(missing)

"""List blocks of six or more lines that occur more than once in the project's code (issue 11).

    python .ci/repeated_blocks.py [--min-lines 6] [--fail-on-logic] [PATH ...]
                                  (default PATH: the four packages)

Lines are compared stripped, with blank lines, comments and docstring-only lines left out, so
that reformatting does not hide a copy. Each repeated block is printed once with every place it
occurs, labelled by what its lines are, read from the syntax tree (``ast``) of each place
(``logic`` if any place is):

- ``imports``: import statements;
- ``argparse``: inside ``add_argument`` (or ``add_parser``, ``add_argument_group``, ...) calls;
- ``data``: inside a literal (tuple, list, set, dict) of constants, or a name bound to one: a
  table, a column list, a class's default;
- ``signature``: a function's header (decorators, ``def``, parameters, return annotation);
- ``arguments``: a line of a call's argument list that holds only plain references, each a
  name, a name's attribute (``net.mass``) or a constant, on a line after the one that names
  the function called; anything computed (an operator, a call, a subscript, a starred or
  keyword argument) is logic, and so is the line that makes the call. So a block is
  ``arguments`` only when it is a list of names handed on unchanged, the same names as the
  parameters of the function it is passed to or as another call of it;
- ``text``: inside a string literal (a docstring or a message);
- ``logic``: anything else (a statement, an expression, a call).

A line made only of closing brackets (``)``, ``],``, ``) -> None:``) takes no label. A block is
``logic`` as soon as one of its lines is; otherwise it takes the label most of its lines have.
Issue 11 allows repeated table data and argparse declarations; imports, signatures, argument
lists and text are shown apart so that a reader can check them. ``arguments`` exists for the
numba kernels' per-step calls (the force and sub-cycle kernels take some twenty arrays): the
real fix, grouping the arrays in named tuples, makes numba count references on every read of
a field and costs the time step 10-25 % (docs/engine_profile.md), so inside the time loop
the arrays stay plain arguments; at the kernels' entry points they are grouped. The summary
counts blocks per label and, for ``logic``, lists the files. The exit status is 0, or with
``--fail-on-logic`` 1 when a block is ``logic`` (nothing is excluded: a repeat in a file that
another branch owns still counts).
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import re
from collections import Counter, defaultdict
from pathlib import Path

PACKAGES = ("tethernet_gym", "optimizers", "benchmarks", "studies")
ARGPARSE_CALLS = frozenset(
    {
        "add_argument",
        "add_parser",
        "add_argument_group",
        "add_mutually_exclusive_group",
        "add_subparsers",
        "set_defaults",
    }
)
LABELS = ("logic", "data", "argparse", "imports", "signature", "arguments", "text")
_CLOSER = re.compile(r"^[)\]}]+[,:]?( -> .+:)?$")

Place = tuple[Path, int, int]


def significant_lines(path: Path) -> list[tuple[int, str]]:
    out = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        text = line.strip()
        if not text or text.startswith("#") or text in ('"""', "'''"):
            continue
        out.append((number, text))
    return out


def repeated_blocks(paths: list[Path], n: int) -> list[list[Place]]:
    """Every repeat, each place as (file, first line, last line) over the repeat's whole extent
    (overlapping windows of one copy merged)."""
    windows: dict[str, list[tuple[Path, int]]] = defaultdict(list)
    key_at: dict[tuple[Path, int], str] = {}
    lines_of: dict[Path, list[tuple[int, str]]] = {}
    for path in paths:
        lines = lines_of[path] = significant_lines(path)
        for i in range(len(lines) - n + 1):
            chunk = "\n".join(text for _, text in lines[i : i + n])
            key = hashlib.sha1(chunk.encode()).hexdigest()
            windows[key].append((path, i))
            key_at[path, i] = key
    blocks = []
    seen: set[tuple[Path, int]] = set()
    for places in windows.values():
        if len(places) < 2 or places[0] in seen:
            continue
        # extend while the next window repeats at every place (and nowhere else)
        k = 0
        while True:
            nxt = {key_at.get((path, i + k + 1)) for path, i in places}
            if len(nxt) != 1 or None in nxt or len(windows[nxt.pop()]) != len(places):
                break
            k += 1
        block = []
        for path, i in places:
            seen.update((path, j) for j in range(i, i + k + n))
            lines = lines_of[path]
            block.append((path, lines[i][0], lines[i + k + n - 1][0]))
        blocks.append(block)
    return blocks


def _constant_literal(node: ast.AST) -> bool:
    """A tuple, list, set or dict whose leaves are all constants (a table, not a computation)."""
    if isinstance(node, ast.Constant):
        return True
    if isinstance(node, ast.UnaryOp) and isinstance(node.operand, ast.Constant):
        return True  # -1.0
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return all(_constant_literal(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return all(k is not None and _constant_literal(k) for k in node.keys) and all(
            _constant_literal(v) for v in node.values
        )
    return False


def _label_of(node: ast.AST) -> str | None:
    if isinstance(node, (ast.Import, ast.ImportFrom)):
        return "imports"
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr in ARGPARSE_CALLS
    ):
        return "argparse"
    if isinstance(node, (ast.Tuple, ast.List, ast.Set, ast.Dict)) and _constant_literal(node):
        return "data"
    if isinstance(node, (ast.Assign, ast.AnnAssign)) and (
        node.value is not None and _constant_literal(node.value)
    ):
        return "data"  # NAME = a constant: a declaration, not a computation
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return "text"
    if isinstance(node, (ast.stmt, ast.expr)):
        return "logic"
    return None


def _plain_reference(node: ast.AST) -> bool:
    """A name, an attribute of a plain reference, or a constant: a value handed on as it is."""
    if isinstance(node, ast.Attribute):
        return _plain_reference(node.value)
    return isinstance(node, (ast.Name, ast.Constant))


def line_labels(path: Path) -> dict[int, str]:
    """Each line's label: that of the innermost labelled node containing it. Imports, argparse
    calls, constant literals and strings are read whole (what lies inside them takes their
    label); a function's header lines are its ``signature``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    labels: dict[int, str] = {}

    def claim(node: ast.AST, label: str) -> None:
        for k in range(node.lineno, node.end_lineno + 1):  # type: ignore[attr-defined]
            labels[k] = label  # a later (inner) node overwrites its parent's label

    def visit(node: ast.AST) -> None:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            for k in range(first, node.body[0].lineno):
                labels[k] = "signature"
            for child in node.body:
                visit(child)
            return
        label = _label_of(node)
        if label is not None:
            claim(node, label)
            if label != "logic":
                return
        if isinstance(node, ast.Call):
            # plain arguments on lines of their own first; anything computed is visited after
            # and claims its lines back as logic (a later claim overwrites)
            called_on = node.func.end_lineno  # type: ignore[attr-defined]
            for arg in node.args:
                if _plain_reference(arg) and arg.lineno > called_on:
                    claim(arg, "arguments")
            for child in ast.iter_child_nodes(node):
                if not (child in node.args and _plain_reference(child)):
                    visit(child)
            return
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return labels


def classify(place: Place, labels_by_file: dict[Path, dict[int, str]]) -> str:
    path, start, end = place
    if path not in labels_by_file:
        labels_by_file[path] = line_labels(path)
    labels = labels_by_file[path]
    counts: Counter[str] = Counter()
    for number, text in significant_lines(path):
        if start <= number <= end and not _CLOSER.match(text):
            counts[labels.get(number, "logic")] += 1
    if not counts or counts["logic"]:
        return "logic"
    return counts.most_common(1)[0][0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("paths", nargs="*", type=Path)
    ap.add_argument("--min-lines", type=int, default=6)
    ap.add_argument("--fail-on-logic", action="store_true", help="exit 1 if a block is logic")
    args = ap.parse_args()
    roots = args.paths or [Path(p) for p in PACKAGES]
    files = sorted(f for r in roots for f in ([r] if r.is_file() else r.rglob("*.py")))
    blocks = repeated_blocks(files, args.min_lines)
    labels_by_file: dict[Path, dict[int, str]] = {}
    tally: Counter[str] = Counter()
    logic_files: Counter[Path] = Counter()
    for places in blocks:
        found = [classify(place, labels_by_file) for place in places]
        label = "logic" if "logic" in found else "arguments" if "arguments" in found else found[0]
        tally[label] += 1
        if label == "logic":
            logic_files.update({p for p, _, _ in places})
        print(f"{label:9s} " + " = ".join(f"{p}:{a}-{b}" for p, a, b in places))
    print(f"{len(blocks)} repeated blocks of >= {args.min_lines} lines in {len(files)} files")
    print("by label: " + ", ".join(f"{k} {tally[k]}" for k in LABELS if tally[k]))
    if logic_files:
        print("files with repeated logic: " + ", ".join(str(p) for p in sorted(logic_files)))
    return 1 if args.fail_on_logic and tally["logic"] else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The repeated-block scan (.ci/repeated_blocks.py) finds copies and labels them by what they are.

Issue 11 allows repeated table data and argparse declarations, not repeated logic; the scan's
label is what a reader trusts, so it is tested on files whose answer is known by construction.
"""

import importlib.util
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("repeated_blocks", ROOT / ".ci/repeated_blocks.py")
assert _spec is not None and _spec.loader is not None
scan = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scan)

LOGIC = """
def total(rows):
    out = 0.0
    for row in rows:
        if row["ok"]:
            out += row["value"] * row["weight"]
        else:
            out -= row["penalty"]
    return out / max(len(rows), 1)
"""
ARGPARSE = """
def add_options(p):
    p.add_argument(
        "--design",
        type=float,
        default=None,
        help="comma-separated stiffnesses",
    )
"""
TABLE = """
COLUMNS = (
    "problem",
    "optimizer",
    "seed",
    "run_id",
    "level",
    "target",
)
"""


def _labels(tmp_path: Path, body: str, other: str = "") -> list[str]:
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text(textwrap.dedent(body))
    b.write_text("X = 1\n" + textwrap.dedent(other or body))
    blocks = scan.repeated_blocks([a, b], 6)
    cache: dict = {}
    return [scan.classify(places[0], cache) for places in blocks]


def test_a_copied_function_is_logic(tmp_path):
    """A copied loop is found once and called logic (fails if the scan misses it or calls it
    anything else)."""
    assert _labels(tmp_path, LOGIC) == ["logic"]


def test_copied_argparse_declarations_and_tables_are_labelled_so(tmp_path):
    """The same add_argument call, or the same tuple of constants, in two files is argparse or
    data: allowed repeats (fails if either were reported as logic)."""
    assert _labels(tmp_path, ARGPARSE) == ["argparse"]
    assert _labels(tmp_path, TABLE) == ["data"]


def test_a_block_mixing_a_table_and_a_statement_is_logic(tmp_path):
    """A repeat is logic as soon as one of its lines is: a table followed by the same
    computation on it is not excused by the table (fails if the majority label won)."""
    body = TABLE + "\nvalues = sorted(COLUMNS, key=len)\n"
    assert _labels(tmp_path, body) == ["logic"]


def test_reformatting_does_not_hide_a_copy(tmp_path):
    """Indentation, blank lines and comments are ignored (fails if a re-indented copy with a
    comment added were no longer found)."""
    other = "class Holder:\n" + textwrap.indent(
        LOGIC.replace("out = 0.0", "out = 0.0  # start\n\n"), "    "
    )
    assert _labels(tmp_path, LOGIC, other) == ["logic"]


ARGS = """        state.pos,
        state.vel,
        net.mass,
        nodes,
        rest,
        stiffness,
        0,
    )
"""


def _calls(args: str = ARGS, after: str = "") -> tuple[str, str]:
    """The same argument list passed in two different functions (different call lines)."""
    one = "def step(state, net):\n    return advance(\n" + args + after
    two = "def run(net, state):\n    total = advance(\n" + args + after + "    return total\n"
    return one, two


def test_a_repeated_list_of_plain_arguments_is_arguments(tmp_path):
    """The same names handed on to the same function in two places are an argument list,
    shown apart from logic (fails if the label were logic, or data or a signature)."""
    assert _labels(tmp_path, *_calls()) == ["arguments"]


def test_an_argument_list_with_a_computation_is_logic(tmp_path):
    """One computed argument (an operator, a subscript, a call, a starred list) among the
    names makes the repeat logic: the label must not swallow a copied computation (fails if
    it did)."""
    for computed in ("net.mass * 2.0", "state.pos[r]", "scale(net.mass)", "*rest"):
        args = ARGS.replace("        net.mass,", f"        {computed},")
        assert _labels(tmp_path, *_calls(args)) == ["logic"], computed


def test_an_argument_list_running_into_statements_is_logic(tmp_path):
    """A repeat that starts in an argument list and goes on into the statements after the call
    is logic (fails if the argument lines outvoted the statements)."""
    after = "    state.t += dt\n    state.n = state.n + 1\n"
    assert _labels(tmp_path, *_calls(after=after)) == ["logic"]

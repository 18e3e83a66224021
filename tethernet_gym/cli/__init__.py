"""The ``tethernet`` command: model, environment, optimisation and discrepancy workflow.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` (a callable taking the parsed arguments and returning
an exit status). To add a subcommand, add its module name to ``SUBCOMMANDS``.
"""

from __future__ import annotations

import importlib
import os
import sys
import traceback

from tethernet_gym.cli._common import EXIT_BAD_INPUT, EXIT_FAILURE, ArgumentParser

SUBCOMMANDS = (
    "tethernet_gym.cli.simulate",
    "tethernet_gym.cli.tensile",
    "tethernet_gym.cli.animate",
    "tethernet_gym.cli.optimize",
    "tethernet_gym.cli.discrepancy",  # discrepancy, effects, synth
)


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="tethernet",
        description="Space tethered-net deployment with energy dissipation bands (EDB).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # bad input, by the project's convention (UsageError included)
        if os.environ.get("TETHERNET_DEBUG"):
            traceback.print_exc()
        print(f"tethernet {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"tethernet {args.command}: interrupted", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as exc:  # noqa: BLE001 - the last line of defence of a command-line tool
        if os.environ.get("TETHERNET_DEBUG"):
            traceback.print_exc()
        print(f"tethernet {args.command}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

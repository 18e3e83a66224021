"""The ``tethernet`` command: model, environment, optimisation and discrepancy workflow.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` (a callable taking the parsed arguments and returning
an exit status). To add a subcommand, add its module (or the module's dotted name) to
``SUBCOMMANDS``. Exit codes, error
lines and ``--json`` output follow the kit in :mod:`tethernet_gym.cli._common`.
"""

from __future__ import annotations

import importlib
import sys

from tethernet_gym.cli import animate, discrepancy, optimize, simulate, tensile
from tethernet_gym.cli._common import ArgumentParser, main_status

SUBCOMMANDS = (simulate, tensile, animate, optimize, discrepancy)  # discrepancy: + effects, synth


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="tethernet",
        description="Space tethered-net deployment with energy dissipation bands (EDB).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    sub.required = True
    for module in SUBCOMMANDS:
        (importlib.import_module(module) if isinstance(module, str) else module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    return main_status(build_parser(), argv, lambda args: f"tethernet {args.command}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""One-off studies that produce the committed results; not part of the installed package.

Each is run from the repository checkout as ``python -m studies.NAME --out DIR`` and writes only
under ``DIR`` (default ``results/NAME`` relative to the current directory). They use the
installed library (``tethernet_gym``, ``optimizers``, ``benchmarks``: runner, store,
analysis); nothing in the library imports them. docs/architecture.md lists them.
"""

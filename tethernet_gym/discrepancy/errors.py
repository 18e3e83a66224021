"""Errors of the discrepancy workflow."""

from __future__ import annotations


class DataError(ValueError):
    """Measured data (CSV or sidecar) that cannot be used: names the file, column and row.

    A ``ValueError``, so the command line reports it in one line with exit status 2.
    """


class ModelFileError(ValueError):
    """A ``model.json`` that cannot be read, or that belongs to the other experiment."""

"""The project's exception for a malformed design vector.

``DesignError`` subclasses ``ValueError``, so every caller that treats ``ValueError`` as bad
input (the command line maps it to exit status 2) handles it without knowing the class.
"""

from __future__ import annotations


class DesignError(ValueError):
    """A design vector of the wrong length, type or shape, or with impossible values."""

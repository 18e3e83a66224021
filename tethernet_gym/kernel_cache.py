"""Numba's on-disk cache of the kernels, invalidated when any kernel source changes.

Numba keys a cached entry point on the modification time and size of the one file that
defines it, not on the files of the functions it inlines. ``run_batch`` lives in
``kernels_batch.py`` but compiles ``run_deployment`` and every force law into itself, so
after a change to ``kernels_forces.py`` alone (an edit, a ``git pull`` or a branch switch
in an editable install) numba would load the old ``run_batch`` while ``run_deployment``
recompiles: ``simulate_batch`` and ``simulate`` would then disagree, silently. Here every
cached function of this package gets one freshness stamp, the digest of all its kernel
sources, so a change to any of them recompiles them all.

This uses numba's cache-locator classes, an internal of numba (public names since 0.60,
underscored before; checked on 0.59 and 0.68). If a numba release renames them, ``install``
does nothing and numba's own stamp applies.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def kernel_sources(package: Path = PACKAGE) -> list[Path]:
    """The files whose code the compiled entry points contain."""
    return sorted(package.glob("kernels*.py"))


def sources_digest(paths: list[Path]) -> str:
    """SHA-256 over the names and contents of ``paths``."""
    h = hashlib.sha256()
    for p in paths:
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def install() -> bool:
    """Put a locator in front of numba's that stamps this package's kernels with
    ``sources_digest``; True when installed. It must run before the kernels are decorated:
    importing this module runs it, and ``tethernet_gym/__init__.py`` imports it first."""
    try:
        from numba.core import caching  # noqa: PLC0415

        # public names since numba 0.60; before, the same classes with a leading underscore
        bases = [
            getattr(caching, name, None) or getattr(caching, "_" + name)
            for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
        ]
        classes = caching.CacheImpl._locator_classes
    except (ImportError, AttributeError):
        return False
    if any(getattr(c, "_tethernet_stamp", None) for c in classes):
        return True
    digest = sources_digest(kernel_sources())
    ours = []
    for base in bases:

        def from_function(cls, py_func, py_file, _base=base):
            if Path(py_file).resolve().parent != PACKAGE:
                return None
            return _base.from_function.__func__(cls, py_func, py_file)

        ours.append(
            type(
                "Kernel" + base.__name__,
                (base,),
                {
                    "__module__": __name__,
                    "_tethernet_stamp": digest,
                    "get_source_stamp": lambda self: self._tethernet_stamp,
                    "from_function": classmethod(from_function),
                },
            )
        )
    classes[:0] = ours
    return True


install()

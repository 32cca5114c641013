"""numba's on-disk kernel cache, keyed on every kernel source of the package.

``@njit(cache=True)`` stores a function's machine code with a stamp of *its own* source file
only. A kernel that calls a jitted function of another module has that callee compiled in, so
after the callee's source changes the caller's cache still loads, with the old callee inside
(seen once here: a stale ``suite._state_core`` after an edit in ``sfpe.py``). Every kernel
module of this package calls kernels of other modules, so :func:`install` puts a locator in
front of numba's own ones: for functions defined under the package directory it finds the
location numba would use (``NUMBA_CACHE_DIR``, ``__pycache__`` or the user cache, unchanged)
and adds to the source stamp a SHA-256 of every ``.py`` file of the package that contains
``njit``. Any kernel source edit then invalidates every kernel cache of the package once
(recompiled on first use, ``BalanceEstimator.warm_up``); the cache files keep their names,
so stale entries are overwritten, not accumulated. Other packages' numba caches are untouched.

The package ``__init__`` calls :func:`install`; it is a no-op without numba.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

__all__ = ["PACKAGE_DIR", "install", "kernel_digest"]

PACKAGE_DIR = Path(__file__).resolve().parent
_DIGESTS: dict[Path, str] = {}  # package directory → digest of its kernel sources


def kernel_digest(directory: Path) -> str:
    """SHA-256 (hex) over the names and contents of every ``.py`` under ``directory`` that
    contains ``njit``, in sorted path order."""
    h = hashlib.sha256()
    for path in sorted(directory.rglob("*.py")):
        data = path.read_bytes()
        if b"njit" in data:
            h.update(str(path.relative_to(directory)).encode() + b"\0")
            h.update(data)
    return h.hexdigest()


def _owner(py_file: str) -> Path | None:
    """The installed package directory that contains ``py_file``, if any."""
    path = Path(py_file).resolve()
    for directory in _DIGESTS:
        if path.is_relative_to(directory):
            return directory
    return None


def install(directory: Path = PACKAGE_DIR) -> bool:
    """Key the numba cache of every kernel under ``directory`` on all of its kernel sources.

    Idempotent; returns False when numba is not importable (nothing to do).
    """
    try:
        from numba.core import caching
    except ImportError:
        return False
    directory = Path(directory).resolve()
    _DIGESTS[directory] = kernel_digest(directory)
    impl: Any = caching.CacheImpl  # numba 0.68 (older releases: _CacheImpl)
    classes = impl._locator_classes  # shared by every cache implementation (list, in place)
    if any(getattr(c, "_balance_kernel_locator", False) for c in classes):
        return True
    numba_own = list(classes)

    class KernelSourceLocator(caching._CacheLocator):
        """numba's own locator for the function, with the package digest in its stamp."""

        _balance_kernel_locator = True

        def __init__(self, inner: Any, digest: str) -> None:
            self._inner = inner
            self._digest = digest

        def ensure_cache_path(self) -> None:
            self._inner.ensure_cache_path()

        def get_cache_path(self) -> str:
            return str(self._inner.get_cache_path())

        def get_source_stamp(self) -> Any:
            return (self._inner.get_source_stamp(), self._digest)

        def get_disambiguator(self) -> str:
            return str(self._inner.get_disambiguator())

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            owner = _owner(py_file)
            if owner is None:
                return None
            for other in numba_own:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner, _DIGESTS[owner])
            return None

    classes.insert(0, KernelSourceLocator)
    return True

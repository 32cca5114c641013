"""``Closing``: the context-manager half of every object that owns something to close.

A class that is open once constructed and has an idempotent ``close()`` derives from
:class:`Closing` instead of repeating ``__enter__``/``__exit__``: ``with`` returns the object
itself and closes it on the way out, also when the body raised (the exception propagates).
"""

from __future__ import annotations

from types import TracebackType
from typing import Self

__all__ = ["Closing"]


class Closing:
    """Mixin: ``with obj:`` yields ``obj`` and calls ``obj.close()`` on exit, also on error."""

    def close(self) -> None:
        """Release what the object holds (subclasses override; must be idempotent)."""

    def __enter__(self) -> Self:
        """Return the (already open) object."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close, also when the ``with`` body raised (the exception is not suppressed)."""
        self.close()

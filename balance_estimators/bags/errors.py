"""Errors raised while writing, reading or analysing MCAP bags."""

from __future__ import annotations

from balance_estimators.errors import BalanceError

__all__ = ["BagError", "BagFormatError", "MissingTopicError", "UnknownSchemaError"]


class BagError(BalanceError):
    """A bag could not be written or read as expected; the message names the file."""


class BagFormatError(BagError):
    """The file is not a readable MCAP / rosbag2 bag (bad magic, truncated, corrupted)."""


class UnknownSchemaError(BagError):
    """A topic's message type is neither in the typestore nor defined by the bag itself."""


class MissingTopicError(BagError):
    """A topic the caller needs is not in the bag (or has no readable messages)."""

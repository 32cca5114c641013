"""Status codes carried by every balance-point result.

The numeric values are the ``STATUS_*`` constants of ``balance_msgs/msg/BalancePoint``;
this enum is their single source of truth on the Python side.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Status"]


class Status(IntEnum):
    """Why a balance point is (or is not) valid.

    OK                 the point was computed from the model as the thesis defines it.
    NO_CONTACT         no foot in contact: no support polygon, no anchor.
    ZERO_VELOCITY      the state is at rest; the point is its at-rest value (the COG).
    COM_BELOW_ANCHOR   the COM is at or below the anchor / ground height.
    NO_ROOT            more energy than any admissible leg separation absorbs (SFPE, FPE).
    DEGENERATE         the construction is undefined (e.g. no horizontal k_G for the 3D FPE plane).
    AT_THRESHOLD       SFPE: E0 equals m*g*l0 within tolerance (no step, boundary case).
    INVALID_INPUT      the input state was rejected (NaN/inf, unknown joints, stale).
    DISABLED           the estimator is switched off by configuration.
    """

    OK = 0
    NO_CONTACT = 1
    ZERO_VELOCITY = 2
    COM_BELOW_ANCHOR = 3
    NO_ROOT = 4
    DEGENERATE = 5
    AT_THRESHOLD = 6
    INVALID_INPUT = 7
    DISABLED = 8

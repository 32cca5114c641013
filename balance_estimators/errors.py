"""The project's exception family: every error a caller can catch derives from BalanceError."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

__all__ = [
    "BalanceError",
    "ConfigError",
    "GainError",
    "ModelError",
    "SimError",
    "StateError",
    "describe_error",
    "require_finite_fields",
]


class BalanceError(Exception):
    """Base class of every error raised by balance_estimation."""


class ModelError(BalanceError):
    """A robot description could not be loaded or does not match what was expected."""


class StateError(BalanceError):
    """A robot state is malformed (wrong sizes, unknown joint names, NaN/inf)."""


class ConfigError(BalanceError):
    """A parameter or configuration value is out of range or inconsistent."""


class GainError(BalanceError):
    """A gain or design query is malformed (unknown family, bad bounds, bad weights)."""


class SimError(BalanceError):
    """The simulation was asked to do something it cannot (unknown body, bad push)."""


def describe_error(exc: BaseException) -> str:
    """One line for a report: the exception's type and message ("(no message)" without)."""
    text = " ".join(str(exc).split()) or "(no message)"
    return f"{type(exc).__name__}: {text}"


def require_finite_fields(params: Any) -> None:
    """Raise ConfigError naming the first float field of the dataclass instance `params`
    that is NaN or infinite (a parameter set at run time is not checked by a YAML loader)."""
    for f in fields(params):
        value = getattr(params, f.name)
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{type(params).__name__}.{f.name} must be finite; got {value}")

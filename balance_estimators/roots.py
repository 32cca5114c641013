"""Bracketed root finding shared by the FPE (eq. 2.10) and SFPE (eq. 4.14) angle equations.

One safeguarded Newton iteration ("rtsafe"): Newton steps that leave the current sign-change
bracket are replaced by bisection, so the iterate never leaves ``[lo, hi]`` and never produces
NaN. The same code runs on Python floats (per-state path, where ``math`` beats numpy by ~20×
on scalars) and on numpy arrays (batched path): the arithmetic is written once and the few
elementwise helpers come from a backend (:data:`SCALAR` or :data:`VECTOR`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["SCALAR", "VECTOR", "Backend", "newton_bracketed"]


@dataclass(frozen=True)
class Backend:
    """Elementwise helpers for one number type (float or ndarray)."""

    cos: Callable[[Any], Any]
    sin: Callable[[Any], Any]
    sqrt: Callable[[Any], Any]
    atan: Callable[[Any], Any]
    acos: Callable[[Any], Any]
    tan: Callable[[Any], Any]
    where: Callable[[Any, Any, Any], Any]
    isfinite: Callable[[Any], Any]
    logical_or: Callable[[Any, Any], Any]
    logical_and: Callable[[Any, Any], Any]
    logical_not: Callable[[Any], Any]
    all: Callable[[Any], bool]
    minimum: Callable[[Any, Any], Any]
    maximum: Callable[[Any, Any], Any]


def _where(c: Any, a: Any, b: Any) -> Any:
    return a if c else b


SCALAR = Backend(
    cos=math.cos,
    sin=math.sin,
    sqrt=math.sqrt,
    atan=math.atan,
    acos=math.acos,
    tan=math.tan,
    where=_where,
    isfinite=math.isfinite,
    logical_or=lambda a, b: bool(a or b),
    logical_and=lambda a, b: bool(a and b),
    logical_not=lambda a: not a,
    all=bool,
    minimum=min,
    maximum=max,
)

VECTOR = Backend(
    cos=np.cos,
    sin=np.sin,
    sqrt=np.sqrt,
    atan=np.arctan,
    acos=np.arccos,
    tan=np.tan,
    where=np.where,
    isfinite=np.isfinite,
    logical_or=np.logical_or,
    logical_and=np.logical_and,
    logical_not=np.logical_not,
    all=lambda a: bool(np.all(a)),
    minimum=np.minimum,
    maximum=np.maximum,
)


def newton_bracketed(
    fdf: Callable[[Any], tuple[Any, Any]],
    lo: Any,
    hi: Any,
    x0: Any,
    f_lo_positive: Any,
    xp: Backend,
    tol: float = 1e-10,
    max_iter: int = 60,
) -> Any:
    """Root of f in ``[lo, hi]`` (f(lo) and f(hi) of opposite signs), safeguarded Newton.

    Args:
        fdf: x ↦ (f(x), f'(x)).
        lo, hi: bracket ends (lo < hi).
        x0: initial iterate (clipped into the bracket).
        f_lo_positive: whether f(lo) > 0 (then f(hi) < 0), elementwise.
        xp: the backend matching the number type.
        tol: absolute tolerance on x (1e-10 rad ≈ 1e-10 m of step length per m of leg).
        max_iter: iteration cap (bisection alone halves the bracket each step).
    """
    if xp is SCALAR:
        return _newton_scalar(
            fdf, float(lo), float(hi), float(x0), bool(f_lo_positive), tol, max_iter
        )
    x = xp.minimum(xp.maximum(x0, lo), hi)
    for _ in range(max_iter):
        f, df = fdf(x)
        # move the bracket end that has the sign of f(x)
        same_as_lo = xp.where(f_lo_positive, f > 0.0, f < 0.0)
        lo = xp.where(same_as_lo, x, lo)
        hi = xp.where(same_as_lo, hi, x)
        step = f / xp.where(df == 0.0, 1.0, df)
        xn = x - step
        done = xp.logical_and(abs(step) <= tol, df != 0.0)
        outside = xp.logical_or(xn <= lo, xn >= hi)
        bad = xp.logical_or(xp.logical_or(df == 0.0, xp.logical_not(xp.isfinite(xn))), outside)
        xn = xp.where(xp.logical_and(bad, xp.logical_not(done)), 0.5 * (lo + hi), xn)
        done = xp.logical_or(done, f == 0.0)
        x = xp.where(f == 0.0, x, xn)
        if xp.all(done):
            break
    return x


def _newton_scalar(
    fdf: Callable[[float], tuple[float, float]],
    lo: float,
    hi: float,
    x: float,
    f_lo_positive: bool,
    tol: float,
    max_iter: int,
) -> float:
    """The same iteration as :func:`newton_bracketed` with plain branches (per-state speed)."""
    x = min(max(x, lo), hi)
    for _ in range(max_iter):
        f, df = fdf(x)
        if f == 0.0:
            return x
        if (f > 0.0) == f_lo_positive:
            lo = x
        else:
            hi = x
        if df != 0.0:
            step = f / df
            xn = x - step
            if abs(step) <= tol:  # converged (before the bracket test: xn may round onto it)
                return xn
            if not lo < xn < hi:  # also catches NaN
                xn = 0.5 * (lo + hi)
        else:
            xn = 0.5 * (lo + hi)
        x = xn
    return x

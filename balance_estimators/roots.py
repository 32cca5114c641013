"""Bracketed root finding shared by the FPE (eq. 2.10) and SFPE (eq. 4.14) angle equations.

One safeguarded Newton iteration ("rtsafe"): a Newton step that leaves the current sign-change
bracket is replaced by bisection, so the iterate never leaves ``[lo, hi]`` and never produces
NaN. Compiled with numba like the estimator kernels that call it; each solver runs

    for _ in range(MAX_ITER):
        f, df = residual(x, params)
        x, lo, hi, done = safeguarded_step(x, f, df, lo, hi, f_lo_positive)
        if done: break

(the loop is written out in each solver because numba cannot cache a function that receives
another compiled function as an argument).
"""

from __future__ import annotations

from numba import njit

__all__ = ["MAX_ITER", "TOL", "safeguarded_step"]

TOL = 1e-10  # rad: absolute tolerance on the angle (≈ 1e-10 m of step per m of leg)
MAX_ITER = 60  # bisection alone would halve the bracket 60 times


@njit(cache=True)
def safeguarded_step(
    x: float,
    f: float,
    df: float,
    lo: float,
    hi: float,
    f_lo_positive: bool,
    tol: float = TOL,
) -> tuple[float, float, float, bool]:
    """One rtsafe step from x with f(x), f'(x) on the bracket [lo, hi] (f(lo) > 0 iff
    ``f_lo_positive``): returns (next x, lo, hi, converged)."""
    if f == 0.0:
        return x, lo, hi, True
    if (f > 0.0) == f_lo_positive:
        lo = x
    else:
        hi = x
    if df != 0.0:
        step = f / df
        xn = x - step
        if abs(step) <= tol:  # converged (tested first: xn may round onto the bracket)
            return xn, lo, hi, True
        if not lo < xn < hi:  # also catches NaN
            xn = 0.5 * (lo + hi)
    else:
        xn = 0.5 * (lo + hi)
    return xn, lo, hi, False

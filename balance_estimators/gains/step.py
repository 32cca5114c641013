"""The nominal swing-phase step of the 2D 5-link biped, eq. (6.3).

Poses are ``[qp, qb, ql, qk]`` (the thesis's ``q = [qp 0 qb ql qk]`` with the stance knee
fixed at 0, Fig. 6.2a). The step is parameterized by half the initial leg angle ``θp``
(``π/9 ≤ 2θp ≤ π/3``), the swing knee angle at midstance ``θk`` (``0 ≤ θk ≤ π/3``) and the
body angle at midstance ``θb`` (``−π/12 ≤ θb ≤ π/12``):

``q0 = [−θp, −θp, −2θp, 0]``, ``qm = [0, θb, θk, θk]``, ``qf = [θp, θp, 2θp, 0]``  (6.3)

"Smooth transitions between these poses based on quintic splines" is read as one quintic
(minimum-jerk) segment per transition q0→qm and qm→qf, with zero velocity and acceleration
at the three knots, each segment half the step duration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["STEP_LOWER", "STEP_UPPER", "StepTrajectory", "step_trajectory", "step_waypoints"]

FloatArray = NDArray[np.float64]

#: Bounds of (θp, θk, θb), section 6.2.4 (rad).
STEP_LOWER = np.array([np.pi / 18, 0.0, -np.pi / 12])
STEP_UPPER = np.array([np.pi / 6, np.pi / 3, np.pi / 12])


def step_waypoints(step: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``q0, qm, qf`` of eq. (6.3) for (M, 3) step parameters ``(θp, θk, θb)``; each (M, 4)."""
    s = np.atleast_2d(np.asarray(step, dtype=np.float64))
    tp, tk, tb = s[:, 0], s[:, 1], s[:, 2]
    z = np.zeros_like(tp)
    q0 = np.stack([-tp, -tp, -2 * tp, z], axis=1)
    qm = np.stack([z, tb, tk, tk], axis=1)
    qf = np.stack([tp, tp, 2 * tp, z], axis=1)
    return q0, qm, qf


@dataclass(frozen=True, eq=False)
class StepTrajectory:
    """Sampled step trajectories.

    Attributes:
        t: (T,) sample times (s).
        q: (M, T, 4) poses ``[qp, qb, ql, qk]`` (rad).
        qd: (M, T, 4) velocities (rad/s).
        qdd: (M, T, 4) accelerations (rad/s²).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


def _min_jerk(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )


def step_trajectory(step: ArrayLike, t: ArrayLike, duration: float = 1.0) -> StepTrajectory:
    """The quintic-spline step (6.3) sampled at times ``t`` in ``[0, duration]`` (s)."""
    q0, qm, qf = step_waypoints(step)
    t = np.asarray(t, dtype=np.float64)
    half = 0.5 * duration
    first = t <= half
    s = np.where(first, t / half, (t - half) / half)
    p, v, a = _min_jerk(s)
    start = np.where(first[None, :, None], q0[:, None, :], qm[:, None, :])
    delta = np.where(first[None, :, None], (qm - q0)[:, None, :], (qf - qm)[:, None, :])
    q = start + p[None, :, None] * delta
    qd = v[None, :, None] * delta / half
    qdd = a[None, :, None] * delta / half**2
    return StepTrajectory(t=t, q=q, qd=qd, qdd=qdd)

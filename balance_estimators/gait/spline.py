"""Quintic splines for the task-space targets of the gait controller (thesis section 3.2).

The thesis generates every COM and foot trajectory online "using a quintic spline, to allow
specification of the trajectory's initial and final derivatives" (section 3.2). A quintic

    p(t) = c0 + c1 t + c2 t² + c3 t³ + c4 t⁴ + c5 t⁵,   0 ≤ t ≤ T,

is the lowest-order polynomial that meets position, velocity and acceleration at both ends
(six conditions). Orientations are interpolated on SO(3) along the geodesic

    R(t) = R0 · exp(s(t) · log(R0ᵀ R1)),

with a scalar quintic s(t) from 0 to 1 (rest-to-rest), so the angular velocity in the world
frame is ω(t) = ṡ(t) · R0 · log(R0ᵀ R1) and yaw-only rotations reduce to yaw interpolation
along the shortest arc.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ConfigError

__all__ = [
    "PoseSample",
    "PoseSpline",
    "QuinticSpline",
    "RotationSpline",
    "SplineSample",
    "quintic_coefficients",
]

FloatArray = NDArray[np.float64]


def quintic_coefficients(
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    p1: ArrayLike,
    v1: ArrayLike,
    a1: ArrayLike,
    duration: float,
) -> FloatArray:
    """Coefficients c0…c5 (rows) of the quintic meeting both end conditions.

    Args:
        p0, v0, a0: start position [m], velocity [m/s], acceleration [m/s²] (same shape).
        p1, v1, a1: end position, velocity, acceleration.
        duration: T [s], strictly positive.

    Returns:
        Array of shape (6, d): p(t) = Σ c_k t^k.
    """
    if not (duration > 0.0 and np.isfinite(duration)):
        raise ConfigError(
            f"spline duration must be a positive finite number of seconds, got {duration}"
        )
    P0, V0, A0, P1, V1, A1 = (
        np.atleast_1d(np.asarray(x, dtype=float)) for x in (p0, v0, a0, p1, v1, a1)
    )
    T = float(duration)
    c0, c1, c2 = P0, V0, 0.5 * A0
    # Remaining three conditions at t = T solved in closed form.
    h = P1 - P0 - V0 * T - 0.5 * A0 * T**2
    dv = V1 - V0 - A0 * T
    da = A1 - A0
    c3 = (10.0 * h - 4.0 * dv * T + 0.5 * da * T**2) / T**3
    c4 = (-15.0 * h + 7.0 * dv * T - da * T**2) / T**4
    c5 = (6.0 * h - 3.0 * dv * T + 0.5 * da * T**2) / T**5
    return np.vstack([c0, c1, c2, c3, c4, c5])


@dataclass(frozen=True)
class SplineSample:
    """Position [m], velocity [m/s] and acceleration [m/s²] of a spline at one instant."""

    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


@dataclass(frozen=True)
class QuinticSpline:
    """A vector quintic on [t0, t0 + T]; outside it holds the end state (clamped time).

    Before t0 it returns the start sample, after t0 + T the end sample (position, velocity and
    acceleration at the boundary), so a finished trajectory simply holds its goal.
    """

    coefficients: FloatArray
    start_time: float
    duration: float

    @classmethod
    def through(
        cls,
        p0: ArrayLike,
        p1: ArrayLike,
        duration: float,
        *,
        start_time: float = 0.0,
        v0: ArrayLike | None = None,
        a0: ArrayLike | None = None,
        v1: ArrayLike | None = None,
        a1: ArrayLike | None = None,
    ) -> QuinticSpline:
        """Spline from p0 to p1 in `duration` seconds; omitted derivatives are zero."""
        z = np.zeros_like(np.atleast_1d(np.asarray(p0, dtype=float)))
        c = quintic_coefficients(
            p0,
            z if v0 is None else v0,
            z if a0 is None else a0,
            p1,
            z if v1 is None else v1,
            z if a1 is None else a1,
            duration,
        )
        return cls(coefficients=c, start_time=float(start_time), duration=float(duration))

    @property
    def end_time(self) -> float:
        """t0 + T [s]."""
        return self.start_time + self.duration

    def sample(self, t: float) -> SplineSample:
        """Evaluate p, ṗ, p̈ at absolute time t [s] (clamped to the spline's interval)."""
        tau = min(max(t - self.start_time, 0.0), self.duration)
        c = self.coefficients
        powers = tau ** np.arange(6)
        p = powers @ c
        v = (np.arange(1, 6) * powers[:5]) @ c[1:]
        a = (np.array([2.0, 6.0, 12.0, 20.0]) * powers[:4]) @ c[2:]
        return SplineSample(position=p, velocity=v, acceleration=a)


@dataclass(frozen=True)
class RotationSpline:
    """Geodesic SO(3) interpolation R0 → R1 with a rest-to-rest quintic time law s(t)."""

    start_rotation: FloatArray
    axis_angle: FloatArray  # log(R0ᵀ R1), body frame of R0 [rad]
    law: QuinticSpline = field(repr=False)

    @classmethod
    def between(
        cls, R0: ArrayLike, R1: ArrayLike, duration: float, *, start_time: float = 0.0
    ) -> RotationSpline:
        """Interpolate from rotation matrix R0 to R1 in `duration` seconds."""
        Ra = np.asarray(R0, dtype=float)
        Rb = np.asarray(R1, dtype=float)
        w = np.asarray(pin.log3(Ra.T @ Rb), dtype=float)
        law = QuinticSpline.through([0.0], [1.0], duration, start_time=start_time)
        return cls(start_rotation=Ra.copy(), axis_angle=w, law=law)

    def sample(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Rotation matrix and world-frame angular velocity [rad/s] at time t [s]."""
        s = self.law.sample(t)
        R = self.start_rotation @ pin.exp3(float(s.position[0]) * self.axis_angle)
        omega = float(s.velocity[0]) * (self.start_rotation @ self.axis_angle)
        return np.asarray(R, dtype=float), np.asarray(omega, dtype=float)


@dataclass(frozen=True)
class PoseSample:
    """A 6-D pose target: position [m], rotation matrix, linear [m/s] and angular [rad/s] velocity.

    Both velocities are expressed in the world frame.
    """

    position: FloatArray
    rotation: FloatArray
    linear_velocity: FloatArray
    angular_velocity: FloatArray

    @property
    def quaternion_xyzw(self) -> FloatArray:
        """Orientation as a unit quaternion (x, y, z, w), as in geometry_msgs/Quaternion."""
        return np.asarray(pin.Quaternion(self.rotation).coeffs(), dtype=float)

    @property
    def yaw(self) -> float:
        """Heading of the body x axis about world z [rad]."""
        return float(np.arctan2(self.rotation[1, 0], self.rotation[0, 0]))

    @staticmethod
    def at_rest(position: ArrayLike, rotation: ArrayLike) -> PoseSample:
        """A pose held still."""
        return PoseSample(
            position=np.asarray(position, dtype=float).copy(),
            rotation=np.asarray(rotation, dtype=float).copy(),
            linear_velocity=np.zeros(3),
            angular_velocity=np.zeros(3),
        )


@dataclass(frozen=True)
class PoseSpline:
    """Position quintic plus geodesic rotation spline over the same interval."""

    translation: QuinticSpline
    rotation: RotationSpline

    @classmethod
    def between(
        cls,
        start: PoseSample,
        goal_position: ArrayLike,
        goal_rotation: ArrayLike,
        duration: float,
        *,
        start_time: float = 0.0,
        goal_velocity: ArrayLike | None = None,
    ) -> PoseSpline:
        """Pose trajectory starting from `start` (keeping its linear velocity) to a goal pose."""
        tr = QuinticSpline.through(
            start.position,
            goal_position,
            duration,
            start_time=start_time,
            v0=start.linear_velocity,
            v1=goal_velocity,
        )
        rot = RotationSpline.between(start.rotation, goal_rotation, duration, start_time=start_time)
        return cls(translation=tr, rotation=rot)

    @property
    def end_time(self) -> float:
        """Time [s] at which the goal is reached."""
        return self.translation.end_time

    @property
    def goal_position(self) -> FloatArray:
        """Position [m] at the end of the spline."""
        return self.translation.sample(self.end_time).position

    def sample(self, t: float) -> PoseSample:
        """Pose and velocities at time t [s] (clamped to the interval)."""
        s = self.translation.sample(t)
        R, w = self.rotation.sample(t)
        return PoseSample(
            position=s.position, rotation=R, linear_velocity=s.velocity, angular_velocity=w
        )

"""The horizontal push on the robot, observed as the COM acceleration the robot's own contact
forces do not explain.

Centroidal dynamics with one contact wrench at the COP p (no moment about a horizontal axis
there): m c̈ = f + f_ext − m g ẑ and k̇_G = (p − c) × f (+ the external force's moment about
the COM). With f_z = m (c̈_z + g), h = c_z − ground height and k the centroidal angular
momentum per unit mass (k_G / m, m²/s), the horizontal part of f follows from k̇_G's
horizontal part, and whatever else accelerates the COM is an external force per unit mass:

    a_ext = c̈_xy − (c̈_z + g)(c − p)_xy / h + (k̇ × ẑ)_xy / h,

c̈ and k̇ the low-pass filtered differences of the measured COM velocity and k. Without the
angular momentum it falls back to the LIPM behind the ICP (thesis section 2.2, eq. 2.9: fixed
height, no flywheel), a_ext = c̈_xy − (g / h)(c − p)_xy, in which the hip strategy's angular
momentum rate and the COM's vertical acceleration show up as pushes too.

The gait uses it to tell a push in a walking swing from the walk's own motion
(`GaitParameters.walk_push_accel`): a push is a step change of a_ext for its duration, while
the robot's own fall, however fast, is explained by its contact force. A push above the COM
(at height d over it) also turns the body: its moment enters k̇ and the reading is about
(1 + d / h) f_ext / m (measured on the biped pushed at the torso centre: 1.45-1.55 × the
applied force per mass). Measured on the biped walking at 0.1, 0.2 and 0.3 m/s without a
push, in single support: the full form reads at most 0.4-0.75 m/s² across the heading
towards the swing foot (1.4-1.6 m/s² in magnitude), the LIPM form 0.8-1.5 (5-6 in magnitude,
mostly along the heading); a 10.5 N·s, 0.1 s push on the 30 kg robot (3.5 m/s² applied)
reads 5.4 m/s² from the side (LIPM 4.0), and from 45° 3.6 across the heading (LIPM 2.3),
within 0.02 s of its start (LIPM: 0.05 s).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["PushObserver"]

FloatArray = NDArray[np.float64]


class PushObserver:
    """a_ext of the module docstring, updated once per control tick.

    Args:
        time_constant: first-order low-pass on the finite-difference COM acceleration [s]
            (0 = none).
        ground_height: height of the ground under the COM [m].
        gravity: [m/s²].
    """

    def __init__(
        self, time_constant: float, ground_height: float = 0.0, gravity: float = 9.81
    ) -> None:
        if not (math.isfinite(time_constant) and time_constant >= 0.0):
            raise ValueError(f"time_constant must be a time >= 0 s; got {time_constant!r}")
        if not (math.isfinite(gravity) and gravity > 0.0):
            raise ValueError(f"gravity must be > 0 m/s²; got {gravity!r}")
        self.time_constant = float(time_constant)
        self.ground_height = float(ground_height)
        self.gravity = float(gravity)
        self.reset()

    def reset(self) -> None:
        """Forget the history: a_ext is zero until two samples have arrived."""
        self._t: float | None = None
        self._v: FloatArray | None = None
        self._accel = np.zeros(3)
        self._k: FloatArray | None = None
        self._k_rate = np.zeros(3)
        self._external = np.zeros(3)

    @property
    def external(self) -> FloatArray:
        """The latest a_ext [m/s²] (3,), vertical component 0; zero without a COP."""
        return self._external.copy()

    def update(
        self,
        time: float,
        com: ArrayLike,
        com_velocity: ArrayLike,
        cop: ArrayLike | None,
        angular_momentum: ArrayLike | None = None,
    ) -> FloatArray:
        """Take one sample (time [s], COM [m], COM velocity [m/s], COP [m] or None, the
        centroidal angular momentum per unit mass k_G / m [m²/s] or None) and return a_ext.
        A sample not later than the previous one is ignored (the last a_ext is returned
        again); a non-finite sample, a COM below the ground or a missing COP give zero (the
        non-finite sample without touching the filter). Without a (finite) angular momentum
        the LIPM form of the module docstring is used, and the angular momentum's history
        starts again with the next one."""
        v = np.asarray(com_velocity, dtype=float)
        c = np.asarray(com, dtype=float)
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(c)) and math.isfinite(time)):
            self._external = np.zeros(3)
            return self.external
        k = None if angular_momentum is None else np.asarray(angular_momentum, dtype=float)
        if k is not None and not np.all(np.isfinite(k)):
            k = None
        if self._t is not None and self._v is not None and time > self._t:
            dt = time - self._t
            gain = dt / (self.time_constant + dt)
            self._accel = self._accel + gain * ((v - self._v) / dt - self._accel)
            if k is not None and self._k is not None:
                self._k_rate = self._k_rate + gain * ((k - self._k) / dt - self._k_rate)
        elif self._t is not None and time <= self._t:
            return self.external  # a repeated or out-of-order sample: keep what we have
        if k is None or self._k is None:
            self._k_rate = np.zeros(3)  # no rate without two samples in a row
        self._t, self._v, self._k = float(time), v.copy(), None if k is None else k.copy()
        h = float(c[2]) - self.ground_height
        p = None if cop is None else np.asarray(cop, dtype=float)
        if p is None or h <= 0.0 or not np.all(np.isfinite(p[:2])):
            self._external = np.zeros(3)
            return self.external
        ext = np.zeros(3)
        offset = c[:2] - p[:2]
        if k is None:
            ext[:2] = self._accel[:2] - (self.gravity / h) * offset
        else:
            spin = np.array([self._k_rate[1], -self._k_rate[0]])  # (k̇ × ẑ)_xy
            ext[:2] = self._accel[:2] - ((self._accel[2] + self.gravity) * offset - spin) / h
        self._external = ext
        return self.external

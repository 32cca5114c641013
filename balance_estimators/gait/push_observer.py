"""The horizontal push on the robot, observed as the COM acceleration the LIPM does not explain.

The LIPM behind the ICP (thesis section 2.2, eq. 2.9: the COM at a fixed height h, moved by a
horizontal force proportional to its distance from the COP p) gives the horizontal COM
acceleration (g / h)(c − p). Whatever else accelerates the COM horizontally is an external
force per unit mass:

    a_ext = c̈_xy − (g / h)(c − p)_xy,   h = c_z − ground height,

with c̈ the low-pass filtered difference of the measured COM velocity. The gait uses it to
tell a push in a walking swing from the walk's own motion (`GaitParameters.walk_push_accel`):
a push is a step change of a_ext for its duration, while the LIPM's own fall, however fast,
is explained by c − p. The model has no flywheel, so the rate of change of the centroidal
angular momentum (hip strategy) and the vertical acceleration show up in a_ext too; measured
on the biped walking at 0.1 and 0.3 m/s without a push, its component across the heading in
single support stays within 1.5-1.7 m/s² (99th percentile; 2.1 at most), against 3-4.5 m/s²
during a 10.5 N·s, 0.1 s push on the 30 kg robot (3.5 m/s² applied).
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
        self._external = np.zeros(3)

    @property
    def external(self) -> FloatArray:
        """The latest a_ext [m/s²] (3,), vertical component 0; zero without a COP."""
        return self._external.copy()

    def update(
        self, time: float, com: ArrayLike, com_velocity: ArrayLike, cop: ArrayLike | None
    ) -> FloatArray:
        """Take one sample (time [s], COM [m], COM velocity [m/s], COP [m] or None) and
        return a_ext. A sample not later than the previous one is ignored (the last a_ext is
        returned again); a non-finite sample, a COM below the ground or a missing COP give
        zero (the non-finite sample without touching the filter)."""
        v = np.asarray(com_velocity, dtype=float)
        c = np.asarray(com, dtype=float)
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(c)) and math.isfinite(time)):
            self._external = np.zeros(3)
            return self.external
        if self._t is not None and self._v is not None and time > self._t:
            dt = time - self._t
            a = (v - self._v) / dt
            k = dt / (self.time_constant + dt)
            self._accel = self._accel + k * (a - self._accel)
        elif self._t is not None and time <= self._t:
            return self.external  # a repeated or out-of-order sample: keep what we have
        self._t, self._v = float(time), v.copy()
        h = float(c[2]) - self.ground_height
        p = None if cop is None else np.asarray(cop, dtype=float)
        if p is None or h <= 0.0 or not np.all(np.isfinite(p[:2])):
            self._external = np.zeros(3)
            return self.external
        ext = np.zeros(3)
        ext[:2] = self._accel[:2] - (self.gravity / h) * (c[:2] - p[:2])
        self._external = ext
        return self.external

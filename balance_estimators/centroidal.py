"""Centroidal quantities of a floating-base robot (thesis section 2.1.1).

From one Pinocchio ``pin.ccrba`` call: the COM ``C`` (eq. 2.2), its velocity ``v_C``, the
centroidal momentum ``h_C = [m v_C; k_C]`` (eqs. 2.7–2.8), the centroidal composite rigid-body
inertia ``Ĩ_C`` (rotational 3×3 block of the CIM, eq. 2.5), and the average angular velocity
``ω_C = Ĩ_C⁻¹ k_C``. The angular momentum about any point ``P`` follows from the transfer
``k_P = k_C + (C − P) × m v_C``; about the COG ``G`` this is the ``k_G`` of the 3D FPE.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import StateError

__all__ = [
    "CentroidalState",
    "centroidal_core",
    "centroidal_momentum_state",
    "centroidal_state",
    "point_mass_state",
]

FloatArray = NDArray[np.float64]


class CentroidalState(NamedTuple):
    """Centroidal state of the whole robot, world frame, SI units.

    Attributes:
        mass: total mass m, kg.
        com: C, m (3,).
        com_velocity: v_C, m/s (3,).
        angular_momentum: k_C, centroidal angular momentum, N·m·s (3,).
        inertia: Ĩ_C, centroidal rotational inertia, kg·m² (3, 3), eq. (2.5).
        average_angular_velocity: ω_C = Ĩ_C⁻¹ k_C, rad/s (3,).
    """

    mass: float
    com: FloatArray
    com_velocity: FloatArray
    angular_momentum: FloatArray
    inertia: FloatArray
    average_angular_velocity: FloatArray

    def require_finite(self) -> None:
        """Raise StateError unless every number of the state is finite (the estimators'
        public functions call it: NaN in, NaN points out as "valid" would hide the fault;
        ``BalanceEstimator`` reports such states as INVALID_INPUT instead)."""
        parts = (self.com, self.com_velocity, self.angular_momentum, self.inertia)
        if not (math.isfinite(self.mass) and all(np.isfinite(a).all() for a in parts)):
            raise StateError(
                "centroidal state must be finite (mass, com, com_velocity, angular_momentum, "
                f"inertia); got mass {self.mass}, com {np.asarray(self.com).tolist()}, "
                f"com_velocity {np.asarray(self.com_velocity).tolist()}"
            )

    @property
    def linear_momentum(self) -> FloatArray:
        """m v_C, N·s."""
        return self.mass * self.com_velocity

    def angular_momentum_about(self, point: ArrayLike) -> FloatArray:
        """k_P = k_C + (C − P) × m v_C, N·m·s: angular momentum about a fixed point P (m)."""
        px, py, pz = np.asarray(point, dtype=float).tolist()
        cx, cy, cz = self.com.tolist()
        rx, ry, rz = cx - px, cy - py, cz - pz
        m = self.mass
        vx, vy, vz = self.com_velocity.tolist()
        vx, vy, vz = m * vx, m * vy, m * vz
        kx, ky, kz = self.angular_momentum.tolist()
        # r × (m v) by hand: np.cross costs tens of µs per call on 3-vectors, this ~1 µs
        return np.array([kx + ry * vz - rz * vy, ky + rz * vx - rx * vz, kz + rx * vy - ry * vx])


def centroidal_state(
    model: pin.Model, data: pin.Data, q: ArrayLike, v: ArrayLike
) -> CentroidalState:
    """Centroidal state from a Pinocchio configuration ``q`` (nq) and velocity ``v`` (nv).

    Uses ``pin.ccrba`` (which also places the COM in ``data.com[0]``); ``data`` is overwritten.

    Raises:
        StateError: wrong sizes or non-finite values.
    """
    qa = np.asarray(q, dtype=float)
    va = np.asarray(v, dtype=float)
    if qa.shape != (model.nq,) or va.shape != (model.nv,):
        raise StateError(
            f"expected q of shape ({model.nq},) and v of shape ({model.nv},); "
            f"got {qa.shape} and {va.shape}"
        )
    if not (np.isfinite(qa).all() and np.isfinite(va).all()):
        raise StateError("q and v must be finite")
    pin.ccrba(model, data, qa, va)
    mass = float(data.Ig.mass)
    inertia = np.array(data.Ig.inertia, dtype=float)
    v_c, k_c, w_c = centroidal_core(mass, data.hg.vector, inertia)
    return CentroidalState(mass, np.array(data.com[0], dtype=float), v_c, k_c, inertia, w_c)


def centroidal_momentum_state(
    model: pin.Model, data: pin.Data, q: ArrayLike, v: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(C, v_C, k_C / m) from ``pin.computeCentroidalMomentum`` (as fast as
    ``pin.centerOfMass``); k_C / m is the centroidal angular momentum per unit mass [m²/s].
    No input checks (what the gait measures each tick: NaN in, NaN out); ``data`` is
    overwritten."""
    hg = pin.computeCentroidalMomentum(
        model, data, np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    )
    mass = float(data.mass[0])
    return (
        np.array(data.com[0], dtype=float),
        np.array(hg.linear, dtype=float) / mass,
        np.array(hg.angular, dtype=float) / mass,
    )


@njit(cache=True)
def centroidal_core(
    mass: float, hg: FloatArray, inertia: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """From ``pin.ccrba``'s h_G = [m v_C; k_C] (6,) and Ĩ_C: (v_C, k_C, ω_C = Ĩ_C⁻¹ k_C)."""
    k_c = hg[3:6].copy()
    return hg[0:3] / mass, k_c, np.linalg.solve(inertia, k_c)  # type: ignore[return-value]


def point_mass_state(
    mass: float,
    com: ArrayLike,
    com_velocity: ArrayLike,
    inertia: ArrayLike | None = None,
    angular_momentum: ArrayLike | None = None,
) -> CentroidalState:
    """A centroidal state built by hand (point mass when ``inertia`` is None), for analytic use.

    With zero inertia the average angular velocity is defined as 0 (no rotational inertia).
    """
    inertia_a = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    k = np.zeros(3) if angular_momentum is None else np.asarray(angular_momentum, dtype=float)
    w = np.linalg.solve(inertia_a, k) if np.linalg.det(inertia_a) > 0.0 else np.zeros(3)
    return CentroidalState(
        mass=float(mass),
        com=np.asarray(com, dtype=float),
        com_velocity=np.asarray(com_velocity, dtype=float),
        angular_momentum=k,
        inertia=inertia_a,
        average_angular_velocity=w,
    )

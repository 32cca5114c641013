"""Divergent Component of Motion (thesis section 2.1.2).

ξ = C + b v_C, with b the time constant of the DCM dynamics, b = sqrt(Δz_vrp / g) [11]. Here b is
configurable; by default b = sqrt(h / g) with h = z_C − z_G the current COM height above the
ground under it. Under the DCM dynamics with the VRP at a fixed point, ξ̇ = (ξ − VRP)/b and
Ċ = (ξ − C)/b: the COM always moves towards the DCM.

The result carries the 3D ξ and, as the balance point, its projection onto the ground along
gravity (which equals the ICP when the ICP's assumptions hold, section 2.2.1).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.errors import ConfigError
from balance_estimators.ground import GroundModel, ground_height
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon, closest_core

__all__ = ["DcmResult", "dcm", "dcm_core", "dcm_time_constant"]

FloatArray = NDArray[np.float64]
_OK = int(Status.OK)
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)


class DcmResult(NamedTuple):
    """DCM: ``xi`` (3D, m), ``point`` (its ground projection, m), ``b`` (s), flags and status."""

    xi: FloatArray
    point: FloatArray
    b: float
    valid: bool
    step_needed: bool
    status: Status


def dcm_time_constant(height: float, g: float = 9.81) -> float:
    """b = sqrt(h/g), s, for a COM height h (m) above the ground; 0 if h ≤ 0."""
    return math.sqrt(height / g) if height > 0.0 else 0.0


@njit(cache=True)
def dcm_core(
    com: FloatArray,
    com_velocity: FloatArray,
    b: float,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    g: float,
    polygon: FloatArray,
    has_polygon: bool,
) -> tuple[float, float, float, float, float, float, float, bool, bool, int]:
    """ξ = C + b v_C on arrays (b ≤ 0 → sqrt(h/g)): (ξx, ξy, ξz, px, py, pz, b, valid, step,
    status) with (px, py, pz) the ground projection of ξ."""
    cx, cy, cz = com[0], com[1], com[2]
    vx, vy, vz = com_velocity[0], com_velocity[1], com_velocity[2]
    if not b > 0.0:
        zg = ground_height(planes, polygons, counts, cx, cy)
        if not cz - zg > 0.0:
            return cx, cy, cz, cx, cy, zg, 0.0, False, False, _COM_BELOW_ANCHOR
        b = math.sqrt((cz - zg) / g)
    x, y = cx + b * vx, cy + b * vy
    z = ground_height(planes, polygons, counts, x, y)
    status = _ZERO_VELOCITY if vx == 0.0 and vy == 0.0 and vz == 0.0 else _OK
    step = has_polygon and closest_core(polygon, x, y)[3] > 0.0
    return x, y, cz + b * vz, x, y, z, b, True, step, status


def dcm(
    state: CentroidalState,
    ground: GroundModel,
    b: float | None = None,
    g: float = 9.81,
    support: SupportPolygon | None = None,
) -> DcmResult:
    """ξ = C + b v_C. ``b`` in s (None → sqrt(h/g)); status COM_BELOW_ANCHOR if h ≤ 0 and b is
    not given (then ξ = C, invalid), ZERO_VELOCITY at rest, else OK.

    Raises:
        StateError: a non-finite state. ConfigError: ``b`` given but not > 0 (a 0 used to
            mean sqrt(h/g) silently; pass None for that).
    """
    state.require_finite()
    if b is not None and not b > 0.0:
        raise ConfigError(f"dcm time constant b must be > 0 s (None: sqrt(h/g)); got {b}")
    a = ground.arrays()
    poly = np.zeros((0, 3)) if support is None else support.vertices
    r = dcm_core(
        state.com, state.com_velocity, 0.0 if b is None else float(b), a.planes, a.polygons,
        a.counts, g, poly, support is not None,
    )  # fmt: skip
    return DcmResult(np.array(r[0:3]), np.array(r[3:6]), r[6], r[7], r[8], Status(r[9]))

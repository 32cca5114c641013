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
from numpy.typing import NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = ["DcmResult", "dcm", "dcm_time_constant"]

FloatArray = NDArray[np.float64]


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


def dcm(
    state: CentroidalState,
    ground: GroundModel,
    b: float | None = None,
    g: float = 9.81,
    support: SupportPolygon | None = None,
) -> DcmResult:
    """ξ = C + b v_C. ``b`` in s (None → sqrt(h/g)); status COM_BELOW_ANCHOR if h ≤ 0 and b is
    not given (then ξ = C, invalid), ZERO_VELOCITY at rest, else OK."""
    cx, cy, cz = state.com.tolist()
    h = cz - ground.height(cx, cy)
    if b is None:
        if not h > 0.0:
            p = np.array([cx, cy, ground.height(cx, cy)])
            return DcmResult(state.com.copy(), p, 0.0, False, False, Status.COM_BELOW_ANCHOR)
        b = math.sqrt(h / g)
    vx, vy, vz = state.com_velocity.tolist()
    x, y = cx + b * vx, cy + b * vy
    xi = np.array([x, y, cz + b * vz])
    point = np.array([x, y, ground.height(x, y)])
    status = Status.ZERO_VELOCITY if vx == 0.0 and vy == 0.0 and vz == 0.0 else Status.OK
    step = support is not None and support.closest_xy(x, y)[3] > 0.0
    return DcmResult(xi, point, float(b), True, step, status)

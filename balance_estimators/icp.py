"""Instantaneous Capture Point of the LIPM (thesis section 2.2, eq. 2.9).

ξ_xy = G + sqrt(h/g) [ẋ_C, ẏ_C, 0]ᵀ with h = z_C − z_G the COM height above the ground under it
(eq. 2.9). The point is returned on the ground (its height is the ground height at ξ_xy, which
on flat ground is z_G as in eq. 2.9).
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

__all__ = ["IcpResult", "icp"]

FloatArray = NDArray[np.float64]


class IcpResult(NamedTuple):
    """ICP point (m, (3,)), validity, whether it lies outside the support polygon, status."""

    point: FloatArray
    valid: bool
    step_needed: bool
    status: Status


def icp(
    state: CentroidalState,
    ground: GroundModel,
    g: float = 9.81,
    support: SupportPolygon | None = None,
) -> IcpResult:
    """ICP, eq. (2.9). Status COM_BELOW_ANCHOR (h ≤ 0: point G, invalid), ZERO_VELOCITY, OK.

    Args:
        state: centroidal state (C in m, v_C in m/s).
        ground: ground model (gives z_G under C and the height at ξ_xy).
        g: gravitational acceleration, m/s².
        support: if given, ``step_needed`` tells whether ξ_xy lies outside it.
    """
    cx, cy, cz = state.com.tolist()
    zg = ground.height(cx, cy)
    h = cz - zg
    if not h > 0.0:
        return IcpResult(np.array([cx, cy, zg]), False, False, Status.COM_BELOW_ANCHOR)
    vx, vy, _ = state.com_velocity.tolist()
    b = math.sqrt(h / g)
    x, y = cx + b * vx, cy + b * vy
    point = np.array([x, y, ground.height(x, y)])
    status = Status.ZERO_VELOCITY if vx == 0.0 and vy == 0.0 else Status.OK
    step = support is not None and support.closest_xy(x, y)[3] > 0.0
    return IcpResult(point, True, step, status)

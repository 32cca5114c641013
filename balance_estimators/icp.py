"""Instantaneous Capture Point of the LIPM (thesis section 2.2, eq. 2.9).

ξ_xy = G + sqrt(h/g) [ẋ_C, ẏ_C, 0]ᵀ with h = z_C − z_G the COM height above the ground under it
(eq. 2.9). The point is returned on the ground (its height is the ground height at ξ_xy, which
on flat ground is z_G as in eq. 2.9).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel, ground_height
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon, closest_core

__all__ = ["IcpResult", "icp", "icp_core"]

FloatArray = NDArray[np.float64]
_OK = int(Status.OK)
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)


class IcpResult(NamedTuple):
    """ICP point (m, (3,)), validity, whether it lies outside the support polygon, status."""

    point: FloatArray
    valid: bool
    step_needed: bool
    status: Status


@njit(cache=True)
def icp_core(
    com: FloatArray,
    com_velocity: FloatArray,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    g: float,
    polygon: FloatArray,
    has_polygon: bool,
) -> tuple[float, float, float, bool, bool, int]:
    """Eq. (2.9) on arrays: (x, y, z, valid, step_needed, status)."""
    cx, cy = com[0], com[1]
    zg = ground_height(planes, polygons, counts, cx, cy)
    h = com[2] - zg
    if not h > 0.0:
        return cx, cy, zg, False, False, _COM_BELOW_ANCHOR
    b = math.sqrt(h / g)
    x, y = cx + b * com_velocity[0], cy + b * com_velocity[1]
    z = ground_height(planes, polygons, counts, x, y)
    status = _ZERO_VELOCITY if com_velocity[0] == 0.0 and com_velocity[1] == 0.0 else _OK
    step = has_polygon and closest_core(polygon, x, y)[3] > 0.0
    return x, y, z, True, step, status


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
    state.require_finite()
    a = ground.arrays()
    poly = np.zeros((0, 3)) if support is None else support.vertices
    x, y, z, valid, step, status = icp_core(
        state.com, state.com_velocity, a.planes, a.polygons, a.counts, g, poly,
        support is not None,
    )  # fmt: skip
    return IcpResult(np.array([x, y, z]), valid, step, Status(status))

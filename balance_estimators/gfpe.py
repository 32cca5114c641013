r"""Generalized Foot Placement Estimator, as the thesis characterizes it (sections 2.2.2, 3.1, 4.2).

The thesis describes the GFPE [14] only briefly; this module implements that characterization:

* Plane: the vertical plane through the COM C parallel to the COM velocity v_C (its horizontal
  part): û = v_C,h/|v_C,h|, normal n̂ = û × k̂ (so that û = k̂ × n̂ as in section 3.1). With
  k_C = 0 this is exactly the 3D FPE plane (section 3.1).
* Anchor: the orthogonal projection of the COP P into that plane, A = P − ((P − C)·n̂) n̂
  (section 2.2.2/4.2). Without a valid measured COP the support-polygon centroid stands in.
* Model: a point mass (no rotational inertia — "this approach neglects the rotational inertia",
  section 2.2.2) on a rimless wheel with legs of length l = |C − A|, "in pure planar rotation"
  about A until impact.
* Prediction by energy: the state about A is θ0 = signed angle of C − A from the vertical
  (positive along û), ω0 = in-plane velocity normal to the leg / l, E0 = ½ m l² ω0² + m g l cos θ0.
  Pre-impact energy conservation about A, impact by angular-momentum conservation about the new
  foot (ζ = cos 2α for a point mass) and post-impact rise to rest over the new foot: this is the
  SFPE's eq. (4.14) with I = 0 and no motion about the vertical, so the very same residual and
  solver (:func:`balance_estimators.sfpe.solve_step_alpha`) are called with I^ω = I^γ = 0, K = 0.
  β is the elevation angle of the landing point seen from A ("using an elevation angle between
  the stance foot and the desired landing foot location", section 2.2.2), the same
  :func:`balance_estimators.sfpe.step_on_ground` as the SFPE. The point is
  Ŝ = A + 2 l sin α (cos β û + sin β k̂).
* No-step case: "the GFPE equations are not clearly defined when the initial energy is lower
  than the model's peak potential energy … we assume this no-step-required GFPE point is defined
  similarly to the SFPE" (section 4.2): if E0 ≤ m g l and C has not passed A (θ0 ≤ 0), the point
  is on the segment A → G at d_min = sqrt(l² − (E0/mg)²) from A (Fig. 4.3 bottom). The GFPE
  has no concept of the support polygon, so ``step_needed`` is decided by energy alone.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel, ground_height
from balance_estimators.sfpe import DEFAULT_ALPHA_MAX, THRESHOLD_RTOL, no_step_core, step_on_ground
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = ["GfpeResult", "gfpe", "gfpe_core"]

FloatArray = NDArray[np.float64]
_VEL_EPS = 1e-9
_OK = int(Status.OK)
_NO_CONTACT = int(Status.NO_CONTACT)
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)
_NO_ROOT = int(Status.NO_ROOT)
_AT_THRESHOLD = int(Status.AT_THRESHOLD)


class GfpeResult(NamedTuple):
    """GFPE point and its model quantities.

    Attributes:
        point: the GFPE point, m (3,).  valid, step_needed, status: as for every point.
        anchor: A, the COP projected into the plane, m (3,).
        plane_normal: n̂ (3,).  energy: E0, J.  threshold: m g l, J.  alpha: rad.
    """

    point: FloatArray
    valid: bool
    step_needed: bool
    status: Status
    anchor: FloatArray
    plane_normal: FloatArray
    energy: float = 0.0
    threshold: float = 0.0
    alpha: float = 0.0


@njit(cache=True)
def gfpe_core(
    mass: float,
    com: FloatArray,
    com_velocity: FloatArray,
    cop: FloatArray,
    has_cop: bool,
    polygon: FloatArray,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    g: float,
    alpha_max: float,
) -> tuple[
    float, float, float, bool, bool, int, float, float, float, float, float, float, float,
    float,
]:  # fmt: skip
    """The GFPE on arrays: (x, y, z, valid, step_needed, status, Ax, Ay, Az, n̂x, n̂y, E0,
    m g l, α). Without a COP the polygon's vertex mean stands in."""
    cx, cy, cz = com[0], com[1], com[2]
    vx, vy, vz = com_velocity[0], com_velocity[1], com_velocity[2]
    gz = ground_height(planes, polygons, counts, cx, cy)
    k = polygon.shape[0]
    if has_cop:
        px, py, pz = cop[0], cop[1], cop[2]
    elif k > 0:
        px, py, pz = polygon[:, 0].mean(), polygon[:, 1].mean(), polygon[:, 2].mean()
    else:
        return cx, cy, gz, False, True, _NO_CONTACT, cx, cy, gz, 0.0, 0.0, 0.0, 0.0, 0.0
    vh = math.sqrt(vx * vx + vy * vy)
    if vh <= _VEL_EPS:
        return cx, cy, gz, True, False, _ZERO_VELOCITY, px, py, pz, 0.0, 0.0, 0.0, 0.0, 0.0
    ux, uy = vx / vh, vy / vh
    nx, ny = uy, -ux  # n̂ = û × k̂
    off = (px - cx) * nx + (py - cy) * ny
    ax, ay, az = px - off * nx, py - off * ny, pz
    ru = (cx - ax) * ux + (cy - ay) * uy
    rz = cz - az
    if not rz > 0.0:
        return ax, ay, az, False, True, _COM_BELOW_ANCHOR, ax, ay, az, nx, ny, 0.0, 0.0, 0.0
    leg = math.sqrt(ru * ru + rz * rz)
    theta0 = math.atan2(ru, rz)
    omega0 = (vh * math.cos(theta0) - vz * math.sin(theta0)) / leg
    E0 = 0.5 * mass * leg * leg * omega0 * omega0 + mass * g * rz
    thr = mass * g * leg
    if theta0 <= 0.0 and abs(E0 - thr) <= THRESHOLD_RTOL * thr:
        return ax, ay, az, True, False, _AT_THRESHOLD, ax, ay, az, nx, ny, E0, thr, 0.0
    if theta0 <= 0.0 and thr > E0:
        x, y, z = no_step_core(cx, cy, gz, ax, ay, az, E0, mass, g, leg)
        return x, y, z, True, False, _OK, ax, ay, az, nx, ny, E0, thr, 0.0
    alpha, _, no_root, x, y, z = step_on_ground(
        E0, 0.0, 0.0, 0.0, mass, leg, g, ax, ay, az, ux, uy, theta0, alpha_max, 0.0, 0.0,
        planes, polygons, counts,
    )  # fmt: skip
    status = _NO_ROOT if no_root else _OK
    return x, y, z, not no_root, True, status, ax, ay, az, nx, ny, E0, thr, alpha


def gfpe(
    state: CentroidalState,
    cop: ArrayLike | None,
    support: SupportPolygon,
    ground: GroundModel,
    g: float = 9.81,
    alpha_max: float = DEFAULT_ALPHA_MAX,
) -> GfpeResult:
    """GFPE point (see module docstring). ``cop`` in m (None → SP vertex mean).

    Status: NO_CONTACT (no SP and no COP), ZERO_VELOCITY (no horizontal COM velocity: point G),
    COM_BELOW_ANCHOR, AT_THRESHOLD, NO_ROOT (best effort at α_max, invalid), OK.
    """
    state.require_finite()
    a = ground.arrays()
    p = np.zeros(3) if cop is None else np.asarray(cop, dtype=float)
    r = gfpe_core(
        state.mass, state.com, state.com_velocity, p, cop is not None, support.vertices,
        a.planes, a.polygons, a.counts, g, alpha_max,
    )  # fmt: skip
    return GfpeResult(
        np.array(r[0:3]), r[3], r[4], Status(r[5]), np.array(r[6:9]),
        np.array([r[9], r[10], 0.0]), r[11], r[12], r[13],
    )  # fmt: skip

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
  β is the ground slope along û at A ("elevation angle", section 2.2.2). The point is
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
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel
from balance_estimators.sfpe import (
    DEFAULT_ALPHA_MAX,
    THRESHOLD_RTOL,
    no_step_point,
    slope_angle,
    solve_step_alpha,
    step_point,
)
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = ["GfpeResult", "gfpe"]

FloatArray = NDArray[np.float64]
_VEL_EPS = 1e-9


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


def gfpe(
    state: CentroidalState,
    cop: ArrayLike | None,
    support: SupportPolygon,
    ground: GroundModel,
    g: float = 9.81,
    alpha_max: float = DEFAULT_ALPHA_MAX,
) -> GfpeResult:
    """GFPE point (see module docstring). ``cop`` in m (None → SP centroid).

    Status: NO_CONTACT (no SP and no COP), ZERO_VELOCITY (no horizontal COM velocity: point G),
    COM_BELOW_ANCHOR, AT_THRESHOLD, NO_ROOT (best effort at α_max, invalid), OK.
    """
    cx, cy, cz = state.com.tolist()
    vx, vy, vz = state.com_velocity.tolist()
    m = state.mass
    G = np.array([cx, cy, ground.height(cx, cy)])
    if cop is None:
        if support.empty:
            return GfpeResult(G, False, True, Status.NO_CONTACT, G.copy(), np.zeros(3))
        px, py, pz = support.centroid.tolist()
    else:
        px, py, pz = np.asarray(cop, dtype=float).tolist()
    vh = math.hypot(vx, vy)
    if vh <= _VEL_EPS:
        return GfpeResult(G, True, False, Status.ZERO_VELOCITY, np.array([px, py, pz]), np.zeros(3))
    ux, uy = vx / vh, vy / vh
    nx, ny = uy, -ux  # n̂ = û × k̂
    off = (px - cx) * nx + (py - cy) * ny
    A = (px - off * nx, py - off * ny, pz)
    ru = (cx - A[0]) * ux + (cy - A[1]) * uy
    rz = cz - pz
    normal = np.array([nx, ny, 0.0])
    anchor = np.array(A)
    if not rz > 0.0:
        return GfpeResult(anchor.copy(), False, True, Status.COM_BELOW_ANCHOR, anchor, normal)
    leg = math.hypot(ru, rz)
    theta0 = math.atan2(ru, rz)
    omega0 = (vh * math.cos(theta0) - vz * math.sin(theta0)) / leg
    E0 = 0.5 * m * leg * leg * omega0 * omega0 + m * g * rz
    threshold = m * g * leg
    if theta0 <= 0.0 and abs(E0 - threshold) <= THRESHOLD_RTOL * threshold:
        return GfpeResult(
            anchor.copy(), True, False, Status.AT_THRESHOLD, anchor, normal, E0, threshold
        )
    if theta0 <= 0.0 and threshold > E0:
        point = no_step_point(G, anchor, E0, m, g, leg)
        return GfpeResult(point, True, False, Status.OK, anchor, normal, E0, threshold)
    u = (ux, uy)
    beta = slope_angle(ground, A, u)
    alpha, no_root = solve_step_alpha(
        E0, 0.0, 0.0, 0.0, m, leg, g, beta, max(0.0, theta0 + beta), alpha_max
    )
    point = step_point(A, u, leg, alpha, beta)
    status = Status.NO_ROOT if no_root else Status.OK
    return GfpeResult(point, not no_root, True, status, anchor, normal, E0, threshold, alpha)

"""3D Foot Placement Estimator (thesis sections 2.2.2 and 3.1).

The vertical plane through the COM is perpendicular to the horizontal part of k_G, the
angular momentum about the COG G: n = k_G − (k_G·k̂)k̂, n̂ = n/|n| (section 3.1), with
k_G = k_C + (C − G) × m v_C. The centroidal dynamics are projected into that plane — ω from
ω_C·n̂, I_C = n̂ᵀĨ_C n̂, ḣ = v_C·k̂, v = v_C·û, û = k̂ × n̂ — and the planar FPE equation
(2.10) gives φ; F = G + h tan(φ) û. Projection and solve are the very functions of
:mod:`balance_estimators.fpe` (``project_to_plane``, ``planar_fpe``).

With n̂ along the horizontal k_G the planar angular momentum is L = −|k_G,h| < 0, so φ < 0
and F lies on the −û = n̂ × k̂ side, i.e. ahead of the motion. When |k_G,h| vanishes the plane
is undefined: status DEGENERATE, F = G (ZERO_VELOCITY if the robot is at rest).
"""

from __future__ import annotations

import math

import numpy as np

from balance_estimators.centroidal import CentroidalState
from balance_estimators.fpe import DEFAULT_PHI_MAX, FpeResult, planar_fpe, project_to_plane
from balance_estimators.ground import GroundModel
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = ["fpe3d", "fpe3d_plane_normal"]

_K_EPS = 1e-12  # N·m·s: below this |k_G,h| defines no plane


def fpe3d_plane_normal(
    state: CentroidalState, cog: np.ndarray
) -> tuple[float, float, float] | None:
    """n̂ = horizontal part of k_G, normalized (section 3.1); None if it vanishes."""
    kx, ky, _ = state.angular_momentum_about(cog).tolist()
    n = math.hypot(kx, ky)
    if n <= _K_EPS * max(1.0, state.mass):
        return None
    return (kx / n, ky / n, 0.0)


def fpe3d(
    state: CentroidalState,
    ground: GroundModel,
    g: float = 9.81,
    phi_max: float = DEFAULT_PHI_MAX,
    support: SupportPolygon | None = None,
) -> FpeResult:
    """3D FPE point (section 3.1): planar FPE (eq. 2.10) in the plane normal to k_G,h."""
    cx, cy, cz = state.com.tolist()
    G = np.array([cx, cy, ground.height(cx, cy)])
    n = fpe3d_plane_normal(state, G)
    if n is None:
        at_rest = (state.com_velocity.tolist() + state.angular_momentum.tolist()).count(0.0) == 6
        status = Status.ZERO_VELOCITY if at_rest else Status.DEGENERATE
        if not cz > G[2]:
            status = Status.COM_BELOW_ANCHOR
        step = support is not None and support.closest_xy(cx, cy)[3] > 0.0
        return FpeResult(G, 0.0, at_rest, step, status, np.array([0.0, 1.0, 0.0]))
    return planar_fpe(project_to_plane(state, G, n), g, phi_max, support)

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
from numba import njit
from numpy.typing import NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.fpe import DEFAULT_PHI_MAX, FpeResult, planar_fpe_core, project_core
from balance_estimators.ground import GroundModel
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon, closest_core

__all__ = ["fpe3d", "fpe3d_core", "fpe3d_plane_normal"]

FloatArray = NDArray[np.float64]
_K_EPS = 1e-12  # N·m·s per kg: below this |k_G,h| defines no plane
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_DEGENERATE = int(Status.DEGENERATE)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)


@njit(cache=True)
def fpe3d_core(
    mass: float,
    com: FloatArray,
    com_velocity: FloatArray,
    k_c: FloatArray,
    omega_c: FloatArray,
    inertia: FloatArray,
    gz: float,
    g: float,
    phi_max: float,
    polygon: FloatArray,
    has_polygon: bool,
) -> tuple[float, float, float, float, bool, bool, int, float, float]:
    """3D FPE on arrays: (x, y, z, φ, valid, step_needed, status, n̂x, n̂y).

    k_G,h = horizontal part of k_C + (C − G) × m v_C with C − G = (0, 0, h)."""
    cx, cy = com[0], com[1]
    h = com[2] - gz
    kx = k_c[0] - mass * h * com_velocity[1]
    ky = k_c[1] + mass * h * com_velocity[0]
    n = math.sqrt(kx * kx + ky * ky)
    if n <= _K_EPS * max(1.0, mass):
        at_rest = True
        for i in range(3):
            if com_velocity[i] != 0.0 or k_c[i] != 0.0:
                at_rest = False
        status = _ZERO_VELOCITY if at_rest else _DEGENERATE
        if not h > 0.0:
            status = _COM_BELOW_ANCHOR
        step = has_polygon and closest_core(polygon, cx, cy)[3] > 0.0
        return cx, cy, gz, 0.0, at_rest, step, status, 0.0, 1.0
    hd, v, ic, w, ux, uy, nx, ny = project_core(com_velocity, omega_c, inertia, kx / n, ky / n)
    x, y, z, phi, valid, step, status = planar_fpe_core(
        mass, h, hd, v, ic, w, cx, cy, gz, ux, uy, g, phi_max, polygon, has_polygon
    )
    return x, y, z, phi, valid, step, status, nx, ny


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
    state.require_finite()
    cx, cy, _ = state.com.tolist()
    poly = np.zeros((0, 3)) if support is None else support.vertices
    x, y, z, phi, valid, step, status, nx, ny = fpe3d_core(
        state.mass, state.com, state.com_velocity, state.angular_momentum,
        state.average_angular_velocity, state.inertia, ground.height(cx, cy), g, phi_max,
        poly, support is not None,
    )  # fmt: skip
    return FpeResult(np.array([x, y, z]), phi, valid, step, Status(status), np.array([nx, ny, 0.0]))

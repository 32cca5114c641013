r"""Planar Foot Placement Estimator (thesis section 2.2, eq. 2.10) in a vertical plane.

Model (Fig. 2.5b): a reaction-wheel pendulum — point mass m at the COM C with planar rotational
inertia I_C about C and a massless rigid leg whose point foot is placed instantaneously at the
FPE point F on the ground, the leg at angle φ from the vertical, length l = h / cos φ.

Derivation of eq. (2.10) (its right-hand side is lost in the thesis text). In the plane with
horizontal unit û and vertical k̂, let the COM be at height h above the ground with horizontal
speed v, vertical speed ḣ and planar angular velocity ω (positive in the sense that moves C
towards +û over the foot). The foot lands at F = G + h tan φ û, so C − F = (−h tan φ, h).

1. Impact — angular momentum about F is conserved (the impulsive force acts at F):
   k_F = m (h v + h tan φ ḣ) + I_C ω
       = [m h cos φ (ḣ sin φ + v cos φ) + I_C ω cos²φ] / cos²φ.
2. After impact the body rotates rigidly about F with inertia
   I_F = I_C + m l² = (m h² + I_C cos²φ) / cos²φ,  so  T⁺ = k_F² / (2 I_F).
3. Rise — C must reach the top of the arc (directly over F, height l) with zero velocity:
   T⁺ = m g (l − h) = m g h (1 − cos φ) / cos φ.

Eliminating: [m h cos φ (ḣ sin φ + v cos φ) + I_C ω cos²φ]² /
             [2 m g h cos φ (1 − cos φ)(m h² + I_C cos²φ)] = 1,        (eq. 2.10)
i.e. the printed left-hand side equals **1**. It is solved here in the energy form
R(φ) = A² / (2 W) − m g h (1 − cos φ)/cos φ = 0 with A = m h (ḣ sin φ + v cos φ) + I_C ω cos φ
and W = m h² + I_C cos²φ; R(0) = (m h v + I_C ω)²/(2 (m h² + I_C)) ≥ 0 and R → −∞ as
φ → π/2, so a sign change is bracketed on [0, φ_max) (safeguarded Newton, no NaN). The sign of
φ follows the planar angular momentum about G, L = m h v + I_C ω (F lies ahead of the motion).

Sign convention: the thesis projects ω = ω_C · n̂ with û = k̂ × n̂; a rotation about +n̂ moves
the top of a vertical leg towards −û, i.e. against v. So that both terms of A act in the same
physical sense we use ω = −ω_C · n̂ (equivalently: the thesis's ω measured about −n̂). With
this choice L = −k_G · n̂ exactly for a rigid body rotating about n̂.

This module also holds the projection of the centroidal state into a vertical plane (section
3.1), shared with the 3D FPE (:mod:`balance_estimators.fpe3d`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel
from balance_estimators.roots import SCALAR, Backend, newton_bracketed
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = [
    "DEFAULT_PHI_MAX",
    "FpeResult",
    "PlanarState",
    "fpe",
    "fpe_angle",
    "fpe_residual",
    "planar_fpe",
    "project_to_plane",
]

FloatArray = NDArray[np.float64]
DEFAULT_PHI_MAX = 1.2  # rad (≈ 69°): F at most h·tan(1.2) ≈ 2.6 h from G
_VEL_EPS = 1e-9  # m/s, rad/s: below this the state is "at rest"


class PlanarState(NamedTuple):
    """The centroidal state projected into a vertical plane through C (section 3.1).

    Attributes:
        mass: m, kg.
        height: h = z_C − z_G, m.
        vertical_velocity: ḣ = v_C · k̂, m/s.
        horizontal_velocity: v = v_C · û, m/s.
        inertia: I_C = n̂ᵀ Ĩ_C n̂, kg·m².
        angular_velocity: ω = −ω_C · n̂, rad/s (see the module docstring for the sign).
        cog: G, m (3,).
        direction: û = k̂ × n̂ (3,).
        normal: n̂, horizontal unit normal of the plane (3,).
    """

    mass: float
    height: float
    vertical_velocity: float
    horizontal_velocity: float
    inertia: float
    angular_velocity: float
    cog: FloatArray
    direction: FloatArray
    normal: FloatArray


class FpeResult(NamedTuple):
    """A planar (or 3D) FPE point.

    Attributes:
        point: F = G + h tan(φ) û on the ground, m (3,).
        phi: leg angle from the vertical, rad (signed along û).
        valid: whether the point satisfies eq. (2.10).
        step_needed: F lies outside the support polygon (False without a polygon).
        status: why (see :class:`Status`).
        plane_normal: n̂ of the vertical plane used (3,).
    """

    point: FloatArray
    phi: float
    valid: bool
    step_needed: bool
    status: Status
    plane_normal: FloatArray


def project_to_plane(state: CentroidalState, cog: ArrayLike, normal: ArrayLike) -> PlanarState:
    """Project the centroidal state into the vertical plane through C with horizontal normal n̂.

    ω = −ω_C·n̂, I_C = n̂ᵀĨ_C n̂, ḣ = v_C·k̂, v = v_C·û with û = k̂ × n̂ (section 3.1).
    ``normal`` is made horizontal and unit; a zero horizontal part gives n̂ = ŷ.
    """
    n = normal if isinstance(normal, tuple) else np.asarray(normal, dtype=float).tolist()
    nx, ny = float(n[0]), float(n[1])
    norm = math.hypot(nx, ny)
    nx, ny = (nx / norm, ny / norm) if norm > 0.0 else (0.0, 1.0)
    ux, uy = -ny, nx  # û = k̂ × n̂
    g = np.asarray(cog, dtype=float)
    vx, vy, vz = state.com_velocity.tolist()
    wx, wy, _ = state.average_angular_velocity.tolist()
    (i00, i01, _), (_, i11, _), _ = state.inertia.tolist()
    return PlanarState(
        mass=state.mass,
        height=float(state.com[2] - g[2]),
        vertical_velocity=vz,
        horizontal_velocity=vx * ux + vy * uy,
        inertia=nx * nx * i00 + 2.0 * nx * ny * i01 + ny * ny * i11,
        angular_velocity=-(wx * nx + wy * ny),
        cog=g,
        direction=np.array([ux, uy, 0.0]),
        normal=np.array([nx, ny, 0.0]),
    )


def fpe_residual(
    phi: Any, m: Any, h: Any, hd: Any, v: Any, Ic: Any, w: Any, g: float, xp: Backend
) -> tuple[Any, Any]:
    """Energy residual of eq. (2.10), R(φ) = T⁺(φ) − m g h (1 − cos φ)/cos φ (J), and dR/dφ."""
    c = xp.cos(phi)
    s = xp.sin(phi)
    A = m * h * (hd * s + v * c) + Ic * w * c
    dA = m * h * (hd * c - v * s) - Ic * w * s
    W = m * h * h + Ic * c * c
    dW = -2.0 * Ic * c * s
    T = A * A / (2.0 * W)
    dT = A * dA / W - T * dW / W
    U = m * g * h * (1.0 - c) / c
    dU = m * g * h * s / (c * c)
    return T - U, dT - dU


def fpe_angle(
    m: Any,
    h: Any,
    hd: Any,
    v: Any,
    Ic: Any,
    w: Any,
    g: float,
    phi_max: float = DEFAULT_PHI_MAX,
    xp: Backend = SCALAR,
) -> tuple[Any, Any]:
    """Solve eq. (2.10) for the signed leg angle φ (rad) on (−φ_max, φ_max).

    Works elementwise on floats (``xp=SCALAR``) or arrays (``xp=VECTOR``); requires h > 0.

    Returns:
        (φ, no_root): ``no_root`` where even φ_max absorbs too little energy (R(φ_max) > 0);
        there φ = ±φ_max (best effort).
    """
    L = m * h * v + Ic * w
    sgn = xp.where(L < 0.0, -1.0, 1.0)
    vs = sgn * v
    ws = sgn * w
    r_max, _ = fpe_residual(phi_max, m, h, hd, vs, Ic, ws, g, xp)
    no_root = r_max > 0.0
    # small-angle seed: (m h v + Ic ω)² / (2 W0) = m g h φ² / 2  (the ICP limit, see tests)
    W0 = m * h * h + Ic
    seed = xp.minimum(abs(L) / xp.sqrt(m * g * h * W0), 0.5 * phi_max)

    def fdf(x: Any) -> tuple[Any, Any]:
        return fpe_residual(x, m, h, hd, vs, Ic, ws, g, xp)

    phi = newton_bracketed(fdf, 0.0 * seed, phi_max + 0.0 * seed, seed, True, xp)
    phi = xp.where(no_root, phi_max, phi)
    return sgn * phi, no_root


def _rest(p: PlanarState) -> bool:
    return (
        abs(p.horizontal_velocity) <= _VEL_EPS
        and abs(p.vertical_velocity) <= _VEL_EPS
        and abs(p.angular_velocity) <= _VEL_EPS
    )


def planar_fpe(
    p: PlanarState,
    g: float = 9.81,
    phi_max: float = DEFAULT_PHI_MAX,
    support: SupportPolygon | None = None,
) -> FpeResult:
    """FPE point of a planar state: φ from eq. (2.10), F = G + h tan(φ) û.

    Status: COM_BELOW_ANCHOR (h ≤ 0, F = G, invalid), ZERO_VELOCITY (at rest, F = G),
    NO_ROOT (F at ±φ_max, invalid), else OK.
    """
    G = p.cog
    if not p.height > 0.0:
        return FpeResult(G.copy(), 0.0, False, False, Status.COM_BELOW_ANCHOR, p.normal)
    if _rest(p):
        step = support is not None and not support.empty and support.signed_distance(G) > 0.0
        return FpeResult(G.copy(), 0.0, True, step, Status.ZERO_VELOCITY, p.normal)
    phi, no_root = fpe_angle(
        p.mass,
        p.height,
        p.vertical_velocity,
        p.horizontal_velocity,
        p.inertia,
        p.angular_velocity,
        g,
        phi_max,
    )
    d = p.height * math.tan(phi)
    gx, gy, gz = G.tolist()
    x, y = gx + d * float(p.direction[0]), gy + d * float(p.direction[1])
    step = support is not None and support.closest_xy(x, y)[3] > 0.0
    status = Status.NO_ROOT if no_root else Status.OK
    return FpeResult(np.array([x, y, gz]), phi, not no_root, step, status, p.normal)


def fpe(
    state: CentroidalState,
    ground: GroundModel,
    normal: ArrayLike = (0.0, 1.0, 0.0),
    g: float = 9.81,
    phi_max: float = DEFAULT_PHI_MAX,
    support: SupportPolygon | None = None,
) -> FpeResult:
    """Planar FPE (eq. 2.10) in the vertical plane through C with horizontal normal ``normal``.

    The default normal ŷ is the world sagittal plane (û = k̂ × ŷ = −x̂; φ is signed along û).
    The ground height under C sets G and h; F is placed at G's height (flat ground, section 2.2).
    """
    cx, cy, _ = state.com.tolist()
    G = np.array([cx, cy, ground.height(cx, cy)])
    return planar_fpe(project_to_plane(state, G, normal), g, phi_max, support)

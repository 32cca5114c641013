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
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel
from balance_estimators.roots import MAX_ITER, safeguarded_step
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon, closest_core

__all__ = [
    "DEFAULT_PHI_MAX",
    "FpeResult",
    "PlanarState",
    "fpe",
    "fpe_angle",
    "fpe_residual",
    "planar_fpe",
    "planar_fpe_core",
    "project_core",
    "project_to_plane",
]

FloatArray = NDArray[np.float64]
DEFAULT_PHI_MAX = 1.2  # rad (≈ 69°): F at most h·tan(1.2) ≈ 2.6 h from G
_VEL_EPS = 1e-9  # m/s, rad/s: below this the state is "at rest"
_OK = int(Status.OK)
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)
_NO_ROOT = int(Status.NO_ROOT)
_NO_POLYGON = np.zeros((0, 3))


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


@njit(cache=True)
def project_core(
    com_velocity: FloatArray, omega_c: FloatArray, inertia: FloatArray, nx: float, ny: float
) -> tuple[float, float, float, float, float, float, float, float]:
    """Plane quantities (section 3.1) for the horizontal normal (nx, ny): returns
    (ḣ, v, I_C, ω, ûx, ûy, n̂x, n̂y) with û = k̂ × n̂, I_C = n̂ᵀĨ_C n̂, ω = −ω_C·n̂."""
    norm = math.sqrt(nx * nx + ny * ny)
    if norm > 0.0:
        nx, ny = nx / norm, ny / norm
    else:
        nx, ny = 0.0, 1.0
    ux, uy = -ny, nx
    v = com_velocity[0] * ux + com_velocity[1] * uy
    ic = nx * nx * inertia[0, 0] + 2.0 * nx * ny * inertia[0, 1] + ny * ny * inertia[1, 1]
    w = -(omega_c[0] * nx + omega_c[1] * ny)
    return com_velocity[2], v, ic, w, ux, uy, nx, ny


@njit(cache=True)
def fpe_residual(phi: float, p: Any) -> tuple[float, float]:
    """Energy residual of eq. (2.10), R(φ) = T⁺(φ) − m g h (1 − cos φ)/cos φ (J), and dR/dφ;
    ``p`` = (m, h, ḣ, v, I_C, ω, g)."""
    m, h, hd, v, ic, w, g = p
    c = math.cos(phi)
    s = math.sin(phi)
    A = m * h * (hd * s + v * c) + ic * w * c
    dA = m * h * (hd * c - v * s) - ic * w * s
    W = m * h * h + ic * c * c
    dW = -2.0 * ic * c * s
    T = A * A / (2.0 * W)
    dT = A * dA / W - T * dW / W
    U = m * g * h * (1.0 - c) / c
    dU = m * g * h * s / (c * c)
    return T - U, dT - dU


@njit(cache=True)
def fpe_angle(
    m: float,
    h: float,
    hd: float,
    v: float,
    ic: float,
    w: float,
    g: float,
    phi_max: float = DEFAULT_PHI_MAX,
) -> tuple[float, bool]:
    """Solve eq. (2.10) for the signed leg angle φ (rad) on (−φ_max, φ_max); requires h > 0.

    Returns:
        (φ, no_root): ``no_root`` where even φ_max absorbs too little energy (R(φ_max) > 0);
        there φ = ±φ_max (best effort). The root is the first one: the bracket ends where
        the post-impact momentum changes sign (a fast-falling COM).
    """
    L = m * h * v + ic * w
    sgn = -1.0 if L < 0.0 else 1.0
    p = (m, h, hd, sgn * v, ic, sgn * w, g)
    # the bracket ends where the post-impact momentum A(φ) = m h (ḣ sin φ + v cos φ) + I ω cos φ
    # reaches 0 (a COM falling fast, ḣ < 0): beyond it A < 0 and T⁺ grows again, so the roots
    # there are spurious; at that φ, R = −U < 0, so a root lies below it
    hi = phi_max
    if hd < 0.0:
        hi = min(phi_max, math.atan2(abs(L), -m * h * hd))
    r_max, _ = fpe_residual(hi, p)
    if r_max > 0.0:
        return sgn * phi_max, True
    # small-angle seed: (m h v + I ω)² / (2 W0) = m g h φ² / 2  (the ICP limit, see tests)
    x = min(abs(L) / math.sqrt(m * g * h * (m * h * h + ic)), 0.5 * hi)
    lo = 0.0
    for _ in range(MAX_ITER):
        f, df = fpe_residual(x, p)
        x, lo, hi, done = safeguarded_step(x, f, df, lo, hi, True)
        if done:
            break
    return sgn * x, False


@njit(cache=True)
def planar_fpe_core(
    m: float,
    h: float,
    hd: float,
    v: float,
    ic: float,
    w: float,
    gx: float,
    gy: float,
    gz: float,
    ux: float,
    uy: float,
    g: float,
    phi_max: float,
    polygon: FloatArray,
    has_polygon: bool,
) -> tuple[float, float, float, float, bool, bool, int]:
    """FPE point of a planar state: (x, y, z, φ, valid, step_needed, status)."""
    if not h > 0.0:
        return gx, gy, gz, 0.0, False, False, _COM_BELOW_ANCHOR
    if abs(v) <= _VEL_EPS and abs(hd) <= _VEL_EPS and abs(w) <= _VEL_EPS:
        step = has_polygon and closest_core(polygon, gx, gy)[3] > 0.0
        return gx, gy, gz, 0.0, True, step, _ZERO_VELOCITY
    phi, no_root = fpe_angle(m, h, hd, v, ic, w, g, phi_max)
    d = h * math.tan(phi)
    x, y = gx + d * ux, gy + d * uy
    step = has_polygon and closest_core(polygon, x, y)[3] > 0.0
    return x, y, gz, phi, not no_root, step, _NO_ROOT if no_root else _OK


def project_to_plane(state: CentroidalState, cog: ArrayLike, normal: ArrayLike) -> PlanarState:
    """Project the centroidal state into the vertical plane through C with horizontal normal n̂.

    ω = −ω_C·n̂, I_C = n̂ᵀĨ_C n̂, ḣ = v_C·k̂, v = v_C·û with û = k̂ × n̂ (section 3.1).
    ``normal`` is made horizontal and unit; a zero horizontal part gives n̂ = ŷ.
    """
    n = np.asarray(normal, dtype=float)
    g = np.asarray(cog, dtype=float)
    hd, v, ic, w, ux, uy, nx, ny = project_core(
        state.com_velocity, state.average_angular_velocity, state.inertia, float(n[0]), float(n[1])
    )
    return PlanarState(
        state.mass, float(state.com[2] - g[2]), hd, v, ic, w, g,
        np.array([ux, uy, 0.0]), np.array([nx, ny, 0.0]),
    )  # fmt: skip


def planar_fpe(
    p: PlanarState,
    g: float = 9.81,
    phi_max: float = DEFAULT_PHI_MAX,
    support: SupportPolygon | None = None,
) -> FpeResult:
    """FPE point of a planar state: φ from eq. (2.10), F = G + h tan(φ) û.

    Status: COM_BELOW_ANCHOR (h ≤ 0, F = G, invalid), ZERO_VELOCITY (at rest, F = G),
    NO_ROOT (F at ±φ_max, invalid), else OK. ``step_needed``: F outside ``support``.
    """
    poly = _NO_POLYGON if support is None else support.vertices
    x, y, z, phi, valid, step, status = planar_fpe_core(
        p.mass, p.height, p.vertical_velocity, p.horizontal_velocity, p.inertia,
        p.angular_velocity, float(p.cog[0]), float(p.cog[1]), float(p.cog[2]),
        float(p.direction[0]), float(p.direction[1]), g, phi_max, poly, support is not None,
    )  # fmt: skip
    return FpeResult(np.array([x, y, z]), phi, valid, step, Status(status), p.normal)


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
    state.require_finite()
    cx, cy, _ = state.com.tolist()
    G = np.array([cx, cy, ground.height(cx, cy)])
    return planar_fpe(project_to_plane(state, G, normal), g, phi_max, support)

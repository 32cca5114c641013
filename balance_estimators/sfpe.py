r"""Spherical Foot Placement Estimator (thesis chapter 4, eqs. 4.1–4.14, Figs. 4.2–4.5).

Model: one rigid body (mass m, centroidal inertia Ĩ_C) whose COM C is constrained to spherical
motion at fixed leg length about an anchor Â0 on the ground; a second leg of equal length
lands at Â* = Ŝ (rimless wheel with leg separation 2α). No rotation about the stance leg axis.

Anchor (Fig. 4.2): with ξ the DCM (ξ = C + b v_C) and G the ground projection of C,
(a) ξ over the support polygon (SP) → Â0 is the furthest intersection of the SP perimeter
with the ground-projected ray from G through ξ; (b) ξ outside → Â0 is the point of the SP
edge closest to the ground projection of ξ.

State about Â0 (Fig. 4.1b): r = C − Â0, l0 = |r|, θ = polar angle of r from the vertical,
ω = θ̇ = (v_C · e_θ)/l0, γ = azimuth rate = (v_C · e_φ)/(l0 sin θ), where e_φ is the normal of
the vertical plane containing C and Â0. Inertia projections: I^ω_C = e_φᵀ Ĩ_C e_φ,
I^γ_C = k̂ᵀ Ĩ_C k̂. Momenta and energies:

    k^ω = (I^ω_C + m l²) ω = I^ω ω                                  (4.1)
    k^γ = (I^γ_C + m l² sin²θ) γ = I^γ(θ) γ                          (4.2)
    T   = ½ I^ω ω² + ½ I^γ γ² = (k^ω)²/(2 I^ω) + (k^γ)²/(2 I^γ)       (4.3)
    E   = T^ω + T^γ + U,  U = m g l cos θ                            (4.4)

No step (E0 ≤ m g l0, C above the SP; Fig. 4.3 bottom): l* = E0/(m g),
d_min = sqrt(l0² − l*²), Ŝ on the segment from Â0 to G at d_min from Â0.
``E0 = m g l0`` within a relative 1e-9 is reported as Status.AT_THRESHOLD (Ŝ = Â0).

Step (E0 > m g l0, or C not above the SP): k^γ is conserved before impact (T^γ_C =
(k^γ_0)²/(2 I^γ_C), η(θ) = 1 + (m l²/I^γ_C) sin²θ, eq. 4.5), so
T^ω_− = E0 − T^γ_C/η(θ−) − U(θ−)                                   (4.6);
impact in the vertical plane through Â0 and ξ: ζ = (I^ω_C + m l² cos 2α)/I^ω (4.7–4.8),
T^ω_+ = ζ² T^ω_− (4.9); ψ = (I^γ_C − m d₊d₋)/I^γ_−, d = l sin θ (4.10), T^γ_+ = ψ² T^γ_C/η₊
(4.11), T^γ_* = ψ² T^γ_C/η_* (4.12); post impact T^ω_+ = E* − ψ² T^γ_C/η₊ − U₊ (4.13); together

    E* − ψ² T^γ_C/η₊ − U₊ = ζ² (E0 − T^γ_C/η₋ − U₋)                  (4.14)

with θ− = α − β, θ+ = α + β (Fig. 4.5), β the ground slope along the impact direction at Â0
(β = 0 on flat ground), E* = ½ I^ω ω*² + ψ² T^γ_C/η(θ*) + m g l cos θ* (θ* = ω* = 0 by
default; non-zero for walking). Eq. (4.14) is solved for α on [α_lo, α_max] by safeguarded
Newton with an analytic derivative; α_lo = max(0, θ_0i + β) where θ_0i is the current signed
angle of C about Â0 in the impact plane (the impact cannot be in the past). Ŝ = Â0 + 2 l sin α
(cos β û + sin β k̂). If even α_max absorbs too little energy: Status.NO_ROOT, Ŝ at α_max,
valid = False. If the smallest admissible step already suffices (residual ≥ 0 at α_lo), Ŝ is at
α_lo.

Everything is written with T^γ_C/η(θ) = K / J(θ), K = (k^γ_0)²/2, J(θ) = I^γ_C + m l² sin²θ,
which stays finite for a point mass (the GFPE, :mod:`balance_estimators.gfpe`, calls the same
residual with I = 0, K = 0).

Option ``angular_momentum="measured"``: instead of the rigid-body form (4.1)–(4.2), use the
measured angular momentum about the anchor, k_A = k_C + (C − Â0) × m v_C, with k^ω = k_A·e_φ and
k^γ = k_A·k̂, so the body's own spin about its COM (ignored by the thesis's model) is counted.
"""

from __future__ import annotations

import math
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel
from balance_estimators.roots import SCALAR, Backend, newton_bracketed
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon

__all__ = [
    "DEFAULT_ALPHA_MAX",
    "THRESHOLD_RTOL",
    "SfpeResult",
    "SphericalState",
    "no_step_point",
    "select_anchor",
    "sfpe",
    "sfpe_residual",
    "slope_angle",
    "solve_step_alpha",
    "spherical_state",
    "step_point",
]

FloatArray = NDArray[np.float64]
DEFAULT_ALPHA_MAX = 1.2  # rad: half leg separation bound (2α ≤ 137°)
THRESHOLD_RTOL = 1e-9  # |E0 − m g l0| ≤ THRESHOLD_RTOL · m g l0 → AT_THRESHOLD
_EPS = 1e-12
AngularMomentumModel = Literal["thesis", "measured"]


class SfpeResult(NamedTuple):
    """SFPE point Ŝ and the quantities it came from.

    Attributes:
        point: Ŝ, m (3,).
        valid: whether Ŝ satisfies its defining equations.
        step_needed: whether a step is required (step case, or C not above the SP).
        status: see :class:`Status`.
        energy: E0, J (eq. 4.4).
        threshold: m g l0, J.
        alpha: half leg separation α, rad (0 when no step).
        anchor: Â0, m (3,).
        beta: ground slope along the impact direction, rad.
        theta, omega, gamma: spherical state of C about Â0 (rad, rad/s, rad/s).
    """

    point: FloatArray
    valid: bool
    step_needed: bool
    status: Status
    energy: float
    threshold: float
    alpha: float
    anchor: FloatArray
    beta: float = 0.0
    theta: float = 0.0
    omega: float = 0.0
    gamma: float = 0.0


class SphericalState(NamedTuple):
    """Spherical state of C about the anchor (Fig. 4.1b) with the inertia projections.

    Attributes:
        l0: |C − Â0|, m.    theta: polar angle, rad.    omega: θ̇, rad/s.    gamma: azimuth rate.
        e_rho: horizontal unit from Â0 towards C.   e_phi: normal of the C–Â0 vertical plane.
        inertia_omega: I^ω_C, kg·m².   inertia_gamma: I^γ_C, kg·m².
        k_omega, k_gamma: momenta about Â0 (eqs. 4.1, 4.2 or measured), N·m·s.
        energy: E0 (eq. 4.4), J.
    """

    l0: float
    theta: float
    omega: float
    gamma: float
    e_rho: tuple[float, float]
    e_phi: tuple[float, float]
    inertia_omega: float
    inertia_gamma: float
    k_omega: float
    k_gamma: float
    energy: float


def select_anchor(
    support: SupportPolygon, cog: ArrayLike, xi: ArrayLike
) -> tuple[FloatArray, bool]:
    """Anchor Â0 per Fig. 4.2 and whether the DCM is over the SP.

    (a) ξ over the SP: furthest intersection of the perimeter with the ray from G through ξ;
    (b) otherwise: the closest perimeter point to ξ's ground projection. With ξ = G (at rest)
    the closest perimeter point to G is used. ``support`` must not be empty.
    """
    g = np.asarray(cog, dtype=float).tolist()
    x = np.asarray(xi, dtype=float).tolist()
    px, py, pz, dist = support.closest_xy(x[0], x[1])
    if dist <= 0.0 and len(support.vertices) >= 3:
        hit = support.ray_exit_xy(g[0], g[1], x[0] - g[0], x[1] - g[1])
        if hit is None:
            hit = support.closest_xy(g[0], g[1])[:3]
        return np.array(hit), True
    return np.array([px, py, pz]), False


def spherical_state(
    state: CentroidalState,
    anchor: ArrayLike,
    g: float = 9.81,
    angular_momentum: AngularMomentumModel = "thesis",
) -> SphericalState:
    """(θ, ω, γ), l0, I^ω_C, I^γ_C, k^ω, k^γ and E0 of C about the anchor (eqs. 4.1–4.4)."""
    ax, ay, az = np.asarray(anchor, dtype=float).tolist()
    cx, cy, cz = state.com.tolist()
    vx, vy, vz = state.com_velocity.tolist()
    m = state.mass
    rx, ry, rz = cx - ax, cy - ay, cz - az
    rho = math.hypot(rx, ry)
    l0 = math.sqrt(rho * rho + rz * rz)
    theta = math.atan2(rho, rz)
    if rho > _EPS:
        ex, ey = rx / rho, ry / rho
    else:  # C right above Â0: take the plane along the horizontal velocity
        vh = math.hypot(vx, vy)
        ex, ey = (vx / vh, vy / vh) if vh > _EPS else (1.0, 0.0)
    px, py = -ey, ex  # e_φ = k̂ × e_ρ
    st, ct = math.sin(theta), math.cos(theta)
    v_theta = ct * (vx * ex + vy * ey) - st * vz
    v_phi = vx * px + vy * py
    omega = v_theta / l0 if l0 > _EPS else 0.0
    gamma = v_phi / rho if rho > _EPS else 0.0
    (i00, i01, _), (_, i11, _), (_, _, i_g) = state.inertia.tolist()
    i_w = px * px * i00 + 2.0 * px * py * i01 + py * py * i11
    M = m * l0 * l0
    if angular_momentum == "measured":
        kax, kay, kaz = state.angular_momentum_about((ax, ay, az)).tolist()
        k_w = kax * px + kay * py
        k_g = kaz
    elif angular_momentum == "thesis":
        k_w = (i_w + M) * omega
        k_g = (i_g + M * st * st) * gamma
    else:
        raise ValueError(f'angular_momentum must be "thesis" or "measured"; got {angular_momentum}')
    j0 = max(i_g + M * st * st, _EPS)
    energy = k_w * k_w / (2.0 * (i_w + M)) + k_g * k_g / (2.0 * j0) + m * g * rz
    return SphericalState(l0, theta, omega, gamma, (ex, ey), (px, py), i_w, i_g, k_w, k_g, energy)


def sfpe_residual(
    alpha: Any,
    beta: Any,
    E0: Any,
    K: Any,
    i_w: Any,
    i_g: Any,
    m: Any,
    leg: Any,
    g: float,
    theta_star: Any,
    omega_star: Any,
    xp: Backend,
) -> tuple[Any, Any]:
    """Residual f(α) = [E* − T^γ_+ − U_+] − ζ² [E0 − T^γ_− − U_−] of eq. (4.14) (J) and f'(α).

    Args: α, β (rad), E0 (J), K = (k^γ_0)²/2 (J·kg·m²), I^ω_C and I^γ_C (kg·m²), m (kg), leg l (m),
    g (m/s²), θ*, ω* (rad, rad/s); elementwise on floats or arrays (backend ``xp``).
    """
    M = m * leg * leg
    mgl = m * g * leg
    tiny = 1e-12 * M + 1e-300
    tm = alpha - beta
    tp = alpha + beta
    sm, cm = xp.sin(tm), xp.cos(tm)
    sp, cp = xp.sin(tp), xp.cos(tp)
    Jm = xp.maximum(i_g + M * sm * sm, tiny)
    Jp = xp.maximum(i_g + M * sp * sp, tiny)
    Js = xp.maximum(i_g + M * xp.sin(theta_star) ** 2, tiny)
    dJm = 2.0 * M * sm * cm
    dJp = 2.0 * M * sp * cp
    s2 = xp.sin(2.0 * alpha)
    Pn = i_g - M * sp * sm  # (4.10) numerator, d± = l sin θ±
    dPn = -M * s2
    psi = Pn / Jm
    dpsi = (dPn * Jm - Pn * dJm) / (Jm * Jm)
    Iw = i_w + M
    zeta = (i_w + M * xp.cos(2.0 * alpha)) / Iw  # (4.8)
    dzeta = -2.0 * M * s2 / Iw
    Tm = E0 - K / Jm - mgl * cm  # (4.6)
    dTm = K * dJm / (Jm * Jm) + mgl * sm
    inv = 1.0 / Js - 1.0 / Jp
    need = (
        0.5 * Iw * omega_star * omega_star + psi * psi * K * inv + mgl * (xp.cos(theta_star) - cp)
    )
    dneed = 2.0 * psi * dpsi * K * inv + psi * psi * K * dJp / (Jp * Jp) + mgl * sp
    f = need - zeta * zeta * Tm
    df = dneed - 2.0 * zeta * dzeta * Tm - zeta * zeta * dTm
    return f, df


def solve_step_alpha(
    E0: Any,
    K: Any,
    i_w: Any,
    i_g: Any,
    m: Any,
    leg: Any,
    g: float,
    beta: Any,
    alpha_lo: Any,
    alpha_max: float = DEFAULT_ALPHA_MAX,
    theta_star: Any = 0.0,
    omega_star: Any = 0.0,
    xp: Backend = SCALAR,
) -> tuple[Any, Any]:
    """Solve eq. (4.14) for α on [α_lo, α_max]; returns (α, no_root) elementwise.

    ``no_root`` where f(α_max) ≤ 0 (then α = α_max); where f(α_lo) ≥ 0, α = α_lo.
    """

    def fdf(a: Any) -> tuple[Any, Any]:
        return sfpe_residual(a, beta, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star, xp)

    hi = alpha_max + 0.0 * alpha_lo
    f_lo, _ = fdf(alpha_lo)
    f_hi, _ = fdf(hi)
    no_root = f_hi <= 0.0
    small = f_lo >= 0.0
    ok = xp.logical_not(xp.logical_or(no_root, small))
    denom = xp.where(ok, f_hi - f_lo, 1.0)
    # near α_lo the residual grows quadratically (f ≈ f_lo + c (α − α_lo)²), so interpolate
    # in (α − α_lo)² rather than linearly: a far better Newton seed for small steps
    ratio = xp.where(ok, -f_lo / denom, 0.0)
    seed = alpha_lo + xp.sqrt(xp.maximum(ratio, 0.0)) * (hi - alpha_lo)
    if xp is SCALAR and not ok:
        alpha = alpha_lo
    else:
        alpha = newton_bracketed(fdf, alpha_lo, hi, seed, False, xp)
    alpha = xp.where(no_root, hi, xp.where(small, alpha_lo, alpha))
    return alpha, no_root


def slope_angle(
    ground: GroundModel,
    anchor: ArrayLike | tuple[float, float, float],
    direction: tuple[float, float],
) -> float:
    """β: elevation angle of the ground along the horizontal unit ``direction`` at the anchor,
    tan β = −(n·û)/n_z for the ground normal n (rad, positive uphill; eq. 4.14, Fig. 4.5)."""
    a: list[float] = np.asarray(anchor, dtype=float).tolist()
    nx, ny, nz = ground.normal(a[0], a[1])
    if nx == 0.0 and ny == 0.0:
        return 0.0
    return math.atan(-(nx * direction[0] + ny * direction[1]) / nz)


def step_point(
    anchor: ArrayLike | tuple[float, float, float],
    direction: tuple[float, float],
    leg: float,
    alpha: float,
    beta: float,
) -> FloatArray:
    """Ŝ = Â0 + 2 l sin α (cos β û + sin β k̂), m: the foot of the second leg (Fig. 4.5)."""
    a: list[float] = np.asarray(anchor, dtype=float).tolist()
    d = 2.0 * leg * math.sin(alpha)
    return np.array(
        [
            a[0] + d * math.cos(beta) * direction[0],
            a[1] + d * math.cos(beta) * direction[1],
            a[2] + d * math.sin(beta),
        ]
    )


def no_step_point(
    cog: ArrayLike, anchor: ArrayLike, energy: float, m: float, g: float, l0: float
) -> FloatArray:
    """No-step point (section 4.1.1, Fig. 4.3 bottom): l* = E0/(m g), d_min = sqrt(l0² − l*²),
    the point on the segment Â0 → G at horizontal distance d_min from Â0 (m)."""
    a = np.asarray(anchor, dtype=float).tolist()
    G = np.asarray(cog, dtype=float).tolist()
    l_star = min(max(energy / (m * g), 0.0), l0)
    d_min = math.sqrt(max(l0 * l0 - l_star * l_star, 0.0))
    dx, dy = G[0] - a[0], G[1] - a[1]
    dist = math.hypot(dx, dy)
    if dist <= _EPS:
        return np.array(a)
    s = min(d_min / dist, 1.0)
    return np.array([a[0] + s * dx, a[1] + s * dy, a[2] + s * (G[2] - a[2])])


def _impact_direction(
    anchor: tuple[float, float],
    xi: tuple[float, float, float],
    dcm_inside: bool,
    v: tuple[float, float],
    cog: tuple[float, float],
) -> tuple[float, float]:
    """Horizontal unit û of the impact plane through Â0 and ξ, pointing where the step goes."""
    dx, dy = xi[0] - anchor[0], xi[1] - anchor[1]
    if dcm_inside:  # Fig. 4.2a: ξ lies between G and Â0; the step goes on beyond Â0
        dx, dy = -dx, -dy
    n = math.hypot(dx, dy)
    if n <= 1e-9:
        dx, dy = v
        n = math.hypot(dx, dy)
        if n <= _EPS:
            dx, dy = anchor[0] - cog[0], anchor[1] - cog[1]
            n = math.hypot(dx, dy)
            if n <= _EPS:
                return (1.0, 0.0)
    return (dx / n, dy / n)


def sfpe(
    state: CentroidalState,
    support: SupportPolygon,
    ground: GroundModel,
    b: float | None = None,
    g: float = 9.81,
    alpha_max: float = DEFAULT_ALPHA_MAX,
    final_theta: float = 0.0,
    final_omega: float = 0.0,
    angular_momentum: AngularMomentumModel = "thesis",
) -> SfpeResult:
    """The SFPE point (chapter 4) of a centroidal state over a support polygon.

    Args:
        state: centroidal state (m, kg·m², m/s, N·m·s).
        support: support polygon of the feet in contact.
        ground: ground model (COG height; slope β at the anchor).
        b: DCM time constant, s (None → sqrt(h/g)).
        g: gravity, m/s².
        alpha_max: admissible bound of α, rad.
        final_theta, final_omega: desired final state θ*, ω* (0, 0 = at rest over Ŝ).
        angular_momentum: "thesis" (rigid-body eqs. 4.1–4.2) or "measured" (k about Â0).

    Status: NO_CONTACT (empty SP: Ŝ = G, invalid), COM_BELOW_ANCHOR (Ŝ = Â0, invalid),
    ZERO_VELOCITY (Ŝ = G), AT_THRESHOLD (Ŝ = Â0), NO_ROOT (Ŝ at α_max, invalid), OK.
    """
    cx, cy, cz = state.com.tolist()
    vx, vy, vz = state.com_velocity.tolist()
    m = state.mass
    gz = ground.height(cx, cy)
    G = np.array([cx, cy, gz])
    if support.empty:
        return SfpeResult(G, False, True, Status.NO_CONTACT, 0.0, 0.0, 0.0, G.copy())
    h = cz - gz
    bb = b if b is not None else (math.sqrt(h / g) if h > 0.0 else 0.0)
    xi = (cx + bb * vx, cy + bb * vy, gz)
    anchor, dcm_inside = select_anchor(support, G, xi)
    ax, ay, az = anchor.tolist()
    sph = spherical_state(state, anchor, g, angular_momentum)
    l0 = sph.l0
    threshold = m * g * l0
    E0 = sph.energy
    rz = cz - az
    th, om, ga = sph.theta, sph.omega, sph.gamma
    if not rz > 0.0:
        return SfpeResult(
            anchor.copy(), False, True, Status.COM_BELOW_ANCHOR, E0, threshold, 0.0, anchor, 0.0,
            th, om, ga,
        )  # fmt: skip
    g_inside = support.closest_xy(cx, cy)[3] <= 0.0
    if vx == 0.0 and vy == 0.0 and vz == 0.0 and state.angular_momentum.tolist().count(0.0) == 3:
        return SfpeResult(
            G, True, not g_inside, Status.ZERO_VELOCITY, E0, threshold, 0.0, anchor, 0.0,
            th, om, ga,
        )  # fmt: skip
    if g_inside and abs(E0 - threshold) <= THRESHOLD_RTOL * threshold:
        return SfpeResult(
            anchor.copy(), True, False, Status.AT_THRESHOLD, E0, threshold, 0.0, anchor, 0.0,
            th, om, ga,
        )  # fmt: skip
    if g_inside and threshold > E0:
        point = no_step_point(G, anchor, E0, m, g, l0)
        return SfpeResult(
            point, True, False, Status.OK, E0, threshold, 0.0, anchor, 0.0, th, om, ga
        )
    # step case, eqs. (4.5)–(4.14)
    u = _impact_direction((ax, ay), xi, dcm_inside, (vx, vy), (cx, cy))
    beta = slope_angle(ground, (ax, ay, az), u)
    theta_0i = math.atan2((cx - ax) * u[0] + (cy - ay) * u[1], rz)
    alpha_lo = max(0.0, theta_0i + beta)
    K = 0.5 * sph.k_gamma * sph.k_gamma
    alpha, no_root = solve_step_alpha(
        E0, K, sph.inertia_omega, sph.inertia_gamma, m, l0, g, beta, alpha_lo, alpha_max,
        final_theta, final_omega,
    )  # fmt: skip
    point = step_point((ax, ay, az), u, l0, alpha, beta)
    status = Status.NO_ROOT if no_root else Status.OK
    return SfpeResult(
        point, not no_root, True, status, E0, threshold, alpha, anchor, beta, th, om, ga
    )

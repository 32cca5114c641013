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

The no-step case also applies with C beyond an SP edge when ξ is over the SP (C moving
onto the foot, towards the far edge Â0 of Fig. 4.2a): otherwise the step case would put Ŝ = Â0
(α_lo = 0, C behind Â0) with status OK, a jump away from the continuous no-step point.

Step (E0 > m g l0, or neither C nor ξ above the SP): k^γ is conserved before impact (T^γ_C =
(k^γ_0)²/(2 I^γ_C), η(θ) = 1 + (m l²/I^γ_C) sin²θ, eq. 4.5), so
T^ω_− = E0 − T^γ_C/η(θ−) − U(θ−)                                   (4.6);
impact in the vertical plane through Â0 and ξ: ζ = (I^ω_C + m l² cos 2α)/I^ω (4.7–4.8),
T^ω_+ = ζ² T^ω_− (4.9); ψ = (I^γ_C − m d₊d₋)/I^γ_−, d = l sin θ (4.10), T^γ_+ = ψ² T^γ_C/η₊
(4.11), T^γ_* = ψ² T^γ_C/η_* (4.12); post impact T^ω_+ = E* − ψ² T^γ_C/η₊ − U₊ (4.13); together

    E* − ψ² T^γ_C/η₊ − U₊ = ζ² (E0 − T^γ_C/η₋ − U₋)                  (4.14)

with θ− = α − β, θ+ = α + β (Fig. 4.5), β the ground slope along the impact direction at Â0
(β = 0 on flat ground; on planar regions the elevation of the chord Â0 → Ŝ, iterated, see
:func:`step_on_ground`), E* = ½ I^ω ω*² + ψ² T^γ_C/η(θ*) + m g l cos θ* (θ* = ω* = 0 by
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
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.ground import GroundModel, ground_height, ground_normal
from balance_estimators.roots import MAX_ITER, safeguarded_step
from balance_estimators.status import Status
from balance_estimators.support_polygon import SupportPolygon, closest_core, ray_exit_core

__all__ = [
    "DEFAULT_ALPHA_MAX",
    "THRESHOLD_RTOL",
    "SfpeResult",
    "SphericalState",
    "chord_elevation",
    "first_rise",
    "no_step_core",
    "pre_impact_energy",
    "select_anchor",
    "select_anchor_core",
    "sfpe",
    "sfpe_core",
    "sfpe_residual",
    "slope_core",
    "solve_step_alpha",
    "spherical_core",
    "spherical_state",
    "step_bracket",
    "step_on_ground",
    "step_point_core",
    "zeta_zero_alpha",
]

FloatArray = NDArray[np.float64]
DEFAULT_ALPHA_MAX = 1.2  # rad: half leg separation bound (2α ≤ 137°)
THRESHOLD_RTOL = 1e-9  # |E0 − m g l0| ≤ THRESHOLD_RTOL · m g l0 → AT_THRESHOLD
_EPS = 1e-12
_OK = int(Status.OK)
_NO_CONTACT = int(Status.NO_CONTACT)
_ZERO_VELOCITY = int(Status.ZERO_VELOCITY)
_COM_BELOW_ANCHOR = int(Status.COM_BELOW_ANCHOR)
_NO_ROOT = int(Status.NO_ROOT)
_AT_THRESHOLD = int(Status.AT_THRESHOLD)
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


@njit(cache=True)
def select_anchor_core(
    polygon: FloatArray, gx: float, gy: float, xix: float, xiy: float
) -> tuple[float, float, float, bool]:
    """Anchor Â0 per Fig. 4.2 (see :func:`select_anchor`): (x, y, z, DCM over the SP)."""
    px, py, pz, dist = closest_core(polygon, xix, xiy)
    if dist <= 0.0 and polygon.shape[0] >= 3:
        hit, x, y, z = ray_exit_core(polygon, gx, gy, xix - gx, xiy - gy)
        if hit:
            return x, y, z, True
        x, y, z, _ = closest_core(polygon, gx, gy)
        return x, y, z, True
    return px, py, pz, False


@njit(cache=True)
def spherical_core(
    mass: float,
    com: FloatArray,
    com_velocity: FloatArray,
    k_c: FloatArray,
    inertia: FloatArray,
    ax: float,
    ay: float,
    az: float,
    g: float,
    measured: bool,
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """(l0, θ, ω, γ, e_ρx, e_ρy, I^ω_C, I^γ_C, k^ω, k^γ, E0, r_z) of C about (ax, ay, az)."""
    vx, vy, vz = com_velocity[0], com_velocity[1], com_velocity[2]
    rx, ry, rz = com[0] - ax, com[1] - ay, com[2] - az
    rho = math.sqrt(rx * rx + ry * ry)
    l0 = math.sqrt(rho * rho + rz * rz)
    theta = math.atan2(rho, rz)
    if rho > _EPS:
        ex, ey = rx / rho, ry / rho
    else:  # C right above Â0: take the plane along the horizontal velocity
        vh = math.sqrt(vx * vx + vy * vy)
        ex, ey = (vx / vh, vy / vh) if vh > _EPS else (1.0, 0.0)
    px, py = -ey, ex  # e_φ = k̂ × e_ρ
    st, ct = math.sin(theta), math.cos(theta)
    v_theta = ct * (vx * ex + vy * ey) - st * vz
    v_phi = vx * px + vy * py
    omega = v_theta / l0 if l0 > _EPS else 0.0
    gamma = v_phi / rho if rho > _EPS else 0.0
    i_w = px * px * inertia[0, 0] + 2.0 * px * py * inertia[0, 1] + py * py * inertia[1, 1]
    i_g = inertia[2, 2]
    M = mass * l0 * l0
    if measured:  # k_A = k_C + (C − Â0) × m v_C
        kax = k_c[0] + mass * (ry * vz - rz * vy)
        kay = k_c[1] + mass * (rz * vx - rx * vz)
        k_w = kax * px + kay * py
        k_g = k_c[2] + mass * (rx * vy - ry * vx)
    else:
        k_w = (i_w + M) * omega
        k_g = (i_g + M * st * st) * gamma
    j0 = max(i_g + M * st * st, _EPS)
    energy = k_w * k_w / (2.0 * (i_w + M)) + k_g * k_g / (2.0 * j0) + mass * g * rz
    return l0, theta, omega, gamma, ex, ey, i_w, i_g, k_w, k_g, energy, rz


@njit(cache=True)
def sfpe_residual(alpha: float, p: Any) -> tuple[float, float]:
    """Residual f(α) = [E* − T^γ_+ − U_+] − ζ² [E0 − T^γ_− − U_−] of eq. (4.14) (J) and f'(α).

    ``p`` = (β, E0, K = (k^γ_0)²/2, I^ω_C, I^γ_C, m, l, g, θ*, ω*) in rad, J, J·kg·m², kg·m²,
    kg·m², kg, m, m/s², rad, rad/s.
    """
    beta, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star = p
    M = m * leg * leg
    mgl = m * g * leg
    tiny = 1e-12 * M + 1e-300
    tm = alpha - beta
    tp = alpha + beta
    sm, cm = math.sin(tm), math.cos(tm)
    sp, cp = math.sin(tp), math.cos(tp)
    Jm = max(i_g + M * sm * sm, tiny)
    Jp = max(i_g + M * sp * sp, tiny)
    Js = max(i_g + M * math.sin(theta_star) ** 2, tiny)
    dJm = 2.0 * M * sm * cm
    dJp = 2.0 * M * sp * cp
    s2 = math.sin(2.0 * alpha)
    Pn = i_g - M * sp * sm  # (4.10) numerator, d± = l sin θ±
    dPn = -M * s2
    psi = Pn / Jm
    dpsi = (dPn * Jm - Pn * dJm) / (Jm * Jm)
    Iw = i_w + M
    zeta = (i_w + M * math.cos(2.0 * alpha)) / Iw  # (4.8)
    dzeta = -2.0 * M * s2 / Iw
    Tm = E0 - K / Jm - mgl * cm  # (4.6)
    dTm = K * dJm / (Jm * Jm) + mgl * sm
    inv = 1.0 / Js - 1.0 / Jp
    need = 0.5 * Iw * omega_star * omega_star + psi * psi * K * inv
    need += mgl * (math.cos(theta_star) - cp)
    dneed = 2.0 * psi * dpsi * K * inv + psi * psi * K * dJp / (Jp * Jp) + mgl * sp
    return need - zeta * zeta * Tm, dneed - 2.0 * zeta * dzeta * Tm - zeta * zeta * dTm


@njit(cache=True)
def zeta_zero_alpha(i_w: float, m: float, leg: float) -> float:
    """α where ζ of eq. (4.8) vanishes, ½ acos(−I^ω_C/(m l²)) (π/4 for a point mass; π/2
    when I^ω_C ≥ m l²). Past it ζ < 0 and ζ² grows again, so roots there are spurious: at
    that α all the pre-impact energy is lost and f(α) ≥ 0 (for θ* = ω* = 0), so a root of
    eq. (4.14) lies below it whenever f(α_lo) < 0 (thesis section 4.4: 0 ≤ α ≤ π/4)."""
    M = m * leg * leg
    if not i_w < M:
        return 0.5 * math.pi
    return 0.5 * math.acos(-i_w / M)


@njit(cache=True)
def pre_impact_energy(alpha: float, p: Any) -> float:
    """T^ω_− of eq. (4.6) at α (J): negative where the body cannot reach the impact."""
    beta, E0, K, _, i_g, m, leg, g, _, _ = p
    tm = alpha - beta
    J = max(i_g + m * leg * leg * math.sin(tm) ** 2, 1e-12 * m * leg * leg + 1e-300)
    return E0 - K / J - m * g * leg * math.cos(tm)


@njit(cache=True)
def first_rise(p: Any, lo: float, hi: float, samples: int = 48) -> tuple[float, float, bool]:
    """A bracket [a, b] ⊂ [lo, hi] with f(a) < 0 ≤ f(b), the first one from `lo` (f sampled
    at `samples` points), or (lo, hi, False) when f is not negative anywhere sampled."""
    prev = lo
    negative = False
    for k in range(1, samples + 1):
        a = lo + (hi - lo) * k / samples
        f = sfpe_residual(a, p)[0]
        if negative and f >= 0.0:
            return prev, a, True
        negative = f < 0.0
        prev = a
    return lo, hi, False


@njit(cache=True)
def step_bracket(p: Any, lo: float, hi: float, f_lo: float) -> tuple[float, float, bool]:
    """Where the root of eq. (4.14) is searched on [lo, hi] (f(hi) > 0): (lo, hi, take_lo).
    ``take_lo``: f(lo) ≥ 0 and the impact is reachable there (T^ω_− ≥ 0, eq. 4.6), or f is
    never negative: the smallest admissible step suffices. f(lo) ≥ 0 only because the impact
    is unreachable: the bracket of the first rise of f through 0 (:func:`first_rise`)."""
    if f_lo < 0.0:
        return lo, hi, False
    if pre_impact_energy(lo, p) >= 0.0:
        return lo, hi, True
    a, b, found = first_rise(p, lo, hi)
    if not found:
        return lo, hi, True
    return a, b, False


@njit(cache=True)
def solve_step_alpha(
    E0: float,
    K: float,
    i_w: float,
    i_g: float,
    m: float,
    leg: float,
    g: float,
    beta: float,
    alpha_lo: float,
    alpha_max: float = DEFAULT_ALPHA_MAX,
    theta_star: float = 0.0,
    omega_star: float = 0.0,
) -> tuple[float, bool]:
    """Solve eq. (4.14) for α on [α_lo, min(α_max, α_ζ=0)]: (α, no_root).

    The bracket ends where ζ vanishes (:func:`zeta_zero_alpha`; beyond it the residual's
    roots are spurious). ``no_root`` where f ≤ 0 at the bracket's end (then α = α_max). If
    f(α_lo) ≥ 0 the smallest admissible step suffices (α = α_lo) — unless that is only
    because the body cannot reach the impact there (T^ω_− < 0, eq. 4.6, which the model's
    projection onto the impact plane gives near an anchor corner): then α is the first root
    where f rises through 0 beyond α_lo (the point would otherwise jump back onto Â0).
    """
    p = (beta, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star)
    hi_alpha = min(alpha_max, zeta_zero_alpha(i_w, m, leg))
    f_lo, _ = sfpe_residual(alpha_lo, p)
    f_hi, _ = sfpe_residual(hi_alpha, p)
    if f_hi <= 0.0:
        return alpha_max, True
    lo, hi, take_lo = step_bracket(p, alpha_lo, hi_alpha, f_lo)
    if take_lo:
        return alpha_lo, False
    if lo == alpha_lo:
        # near α_lo the residual grows quadratically (f ≈ f_lo + c (α − α_lo)²), so
        # interpolate in (α − α_lo)² rather than linearly: a far better Newton seed
        x = alpha_lo + math.sqrt(-f_lo / (f_hi - f_lo)) * (hi_alpha - alpha_lo)
    else:  # the first rise's bracket
        x = 0.5 * (lo + hi)
    for _ in range(MAX_ITER):
        f, df = sfpe_residual(x, p)
        x, lo, hi, done = safeguarded_step(x, f, df, lo, hi, False)
        if done:
            break
    return x, False


@njit(cache=True)
def slope_core(nx: float, ny: float, nz: float, ux: float, uy: float) -> float:
    """β: elevation angle of the ground (upward normal n) along the horizontal unit û,
    tan β = −(n·û)/n_z (rad, positive uphill; eq. 4.14, Fig. 4.5)."""
    if nx == 0.0 and ny == 0.0:
        return 0.0
    return math.atan(-(nx * ux + ny * uy) / nz)


@njit(cache=True)
def step_point_core(
    ax: float, ay: float, az: float, ux: float, uy: float, leg: float, alpha: float, beta: float
) -> tuple[float, float, float]:
    """Ŝ = Â0 + 2 l sin α (cos β û + sin β k̂), m: the foot of the second leg (Fig. 4.5)."""
    d = 2.0 * leg * math.sin(alpha)
    return ax + d * math.cos(beta) * ux, ay + d * math.cos(beta) * uy, az + d * math.sin(beta)


@njit(cache=True)
def no_step_core(
    gx: float,
    gy: float,
    gz: float,
    ax: float,
    ay: float,
    az: float,
    energy: float,
    m: float,
    g: float,
    l0: float,
) -> tuple[float, float, float]:
    """No-step point (section 4.1.1, Fig. 4.3 bottom): l* = E0/(m g), d_min = sqrt(l0² − l*²),
    the point on the segment Â0 → G at horizontal distance d_min from Â0 (m)."""
    l_star = min(max(energy / (m * g), 0.0), l0)
    d_min = math.sqrt(max(l0 * l0 - l_star * l_star, 0.0))
    dx, dy = gx - ax, gy - ay
    dist = math.sqrt(dx * dx + dy * dy)
    if dist <= _EPS:
        return ax, ay, az
    s = min(d_min / dist, 1.0)
    return ax + s * dx, ay + s * dy, az + s * (gz - az)


@njit(cache=True)
def _impact_direction(
    ax: float,
    ay: float,
    xix: float,
    xiy: float,
    dcm_inside: bool,
    vx: float,
    vy: float,
    gx: float,
    gy: float,
) -> tuple[float, float]:
    """Horizontal unit û of the impact plane through Â0 and ξ, pointing where the step goes."""
    dx, dy = xix - ax, xiy - ay
    if dcm_inside:  # Fig. 4.2a: ξ lies between G and Â0; the step goes on beyond Â0
        dx, dy = -dx, -dy
    n = math.sqrt(dx * dx + dy * dy)
    if n <= 1e-9:
        dx, dy = vx, vy
        n = math.sqrt(dx * dx + dy * dy)
        if n <= _EPS:
            dx, dy = ax - gx, ay - gy
            n = math.sqrt(dx * dx + dy * dy)
            if n <= _EPS:
                return 1.0, 0.0
    return dx / n, dy / n


@njit(cache=True)
def sfpe_core(
    mass: float,
    com: FloatArray,
    com_velocity: FloatArray,
    k_c: FloatArray,
    inertia: FloatArray,
    polygon: FloatArray,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    b: float,
    g: float,
    alpha_max: float,
    theta_star: float,
    omega_star: float,
    measured: bool,
) -> tuple[
    float, float, float, bool, bool, int, float, float, float, float, float, float, float,
    float, float, float,
]:  # fmt: skip
    """The SFPE on arrays (``b`` ≤ 0 → sqrt(h/g)): (Ŝx, Ŝy, Ŝz, valid, step_needed, status,
    E0, m g l0, α, Â0x, Â0y, Â0z, β, θ, ω, γ). See :func:`sfpe`."""
    cx, cy, cz = com[0], com[1], com[2]
    vx, vy, vz = com_velocity[0], com_velocity[1], com_velocity[2]
    gz = ground_height(planes, polygons, counts, cx, cy)
    if polygon.shape[0] == 0:
        return (cx, cy, gz, False, True, _NO_CONTACT, 0.0, 0.0, 0.0, cx, cy, gz, 0.0,
                0.0, 0.0, 0.0)  # fmt: skip
    h = cz - gz
    if not b > 0.0:
        b = math.sqrt(h / g) if h > 0.0 else 0.0
    xix, xiy = cx + b * vx, cy + b * vy
    ax, ay, az, dcm_inside = select_anchor_core(polygon, cx, cy, xix, xiy)
    l0, th, om, ga, _, _, i_w, i_g, _, k_g, E0, rz = spherical_core(
        mass, com, com_velocity, k_c, inertia, ax, ay, az, g, measured
    )
    thr = mass * g * l0
    if not rz > 0.0:
        return ax, ay, az, False, True, _COM_BELOW_ANCHOR, E0, thr, 0.0, ax, ay, az, 0.0, th, om, ga
    g_inside = closest_core(polygon, cx, cy)[3] <= 0.0
    at_rest = vx == 0.0 and vy == 0.0 and vz == 0.0
    at_rest = at_rest and k_c[0] == 0.0 and k_c[1] == 0.0 and k_c[2] == 0.0
    if at_rest and g_inside:  # outside, at rest is the v → 0 limit of the step case below
        return (cx, cy, gz, True, False, _ZERO_VELOCITY, E0, thr, 0.0, ax, ay, az, 0.0,
                th, om, ga)  # fmt: skip
    # no-step region (Fig. 4.3 bottom): C above the SP, or ξ over the SP (C beyond an edge but
    # moving onto the foot: the ray G → ξ ends on the far edge, C cannot pass over it). The
    # step case with ξ over the SP and E0 ≤ m g l0 would give α_lo = 0 (C behind Â0) and
    # f(0) = m g l0 − E0 ≥ 0, i.e. Ŝ = Â0 with status OK and a step flagged: a spurious jump.
    no_step_region = g_inside or dcm_inside
    if no_step_region and abs(E0 - thr) <= THRESHOLD_RTOL * thr:
        return ax, ay, az, True, False, _AT_THRESHOLD, E0, thr, 0.0, ax, ay, az, 0.0, th, om, ga
    if no_step_region and thr > E0:
        x, y, z = no_step_core(cx, cy, gz, ax, ay, az, E0, mass, g, l0)
        return x, y, z, True, False, _OK, E0, thr, 0.0, ax, ay, az, 0.0, th, om, ga
    # step case, eqs. (4.5)–(4.14)
    ux, uy = _impact_direction(ax, ay, xix, xiy, dcm_inside, vx, vy, cx, cy)
    theta_0i = math.atan2((cx - ax) * ux + (cy - ay) * uy, rz)
    alpha, beta, no_root, x, y, z = step_on_ground(
        E0, 0.5 * k_g * k_g, i_w, i_g, mass, l0, g, ax, ay, az, ux, uy, theta_0i, alpha_max,
        theta_star, omega_star, planes, polygons, counts,
    )  # fmt: skip
    status = _NO_ROOT if no_root else _OK
    return x, y, z, not no_root, True, status, E0, thr, alpha, ax, ay, az, beta, th, om, ga


@njit(cache=True)
def chord_elevation(
    alpha: float,
    beta: float,
    ax: float,
    ay: float,
    az: float,
    ux: float,
    uy: float,
    leg: float,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
) -> float:
    """β(α): elevation of the chord of length 2 l sin α from Â0 along û that ends on the
    ground (fixed point of sin β = (h(Â0 + 2 l sin α cos β û) − z_A)/(2 l sin α), from β)."""
    c = 2.0 * leg * math.sin(alpha)
    if c <= _EPS:
        return beta
    for _ in range(8):
        d = c * math.cos(beta)
        r = (ground_height(planes, polygons, counts, ax + d * ux, ay + d * uy) - az) / c
        nxt = math.asin(min(0.95, max(-0.95, r)))
        if abs(nxt - beta) <= 1e-12:
            return nxt
        beta = nxt
    return beta


@njit(cache=True)
def step_on_ground(
    E0: float,
    K: float,
    i_w: float,
    i_g: float,
    m: float,
    leg: float,
    g: float,
    ax: float,
    ay: float,
    az: float,
    ux: float,
    uy: float,
    theta_0: float,
    alpha_max: float,
    theta_star: float,
    omega_star: float,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
) -> tuple[float, float, bool, float, float, float]:
    """Eq. (4.14) with β from the ground (Fig. 4.5): (α, β, no_root, Ŝx, Ŝy, Ŝz).

    On one plane β is its slope along û at Â0, constant, and :func:`solve_step_alpha` solves
    for α. On planar regions β is a function of α (section 4.1.4): the elevation of the chord
    Â0 → Ŝ that ends on the ground (:func:`chord_elevation`), and eq. (4.14) with β(α) is solved
    by bisection (β(α) jumps at region edges; a root across a jump puts Ŝ on the edge).
    ``theta_0`` is the current signed angle of C about Â0 in the impact plane; the impact
    cannot be in the past, so α ≥ θ_0 + β.
    """
    nx, ny, nz = ground_normal(planes, polygons, counts, ax, ay)
    beta = slope_core(nx, ny, nz, ux, uy)
    if planes.shape[0] == 1:
        alpha, no_root = solve_step_alpha(
            E0, K, i_w, i_g, m, leg, g, beta, max(0.0, theta_0 + beta), alpha_max, theta_star,
            omega_star,
        )  # fmt: skip
        x, y, z = step_point_core(ax, ay, az, ux, uy, leg, alpha, beta)
        return alpha, beta, no_root, x, y, z
    lo = max(0.0, theta_0 + beta)
    hi = min(alpha_max, zeta_zero_alpha(i_w, m, leg))  # see solve_step_alpha
    b_lo = chord_elevation(lo, beta, ax, ay, az, ux, uy, leg, planes, polygons, counts)
    b_hi = chord_elevation(hi, beta, ax, ay, az, ux, uy, leg, planes, polygons, counts)
    f_lo = sfpe_residual(lo, (b_lo, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star))[0]
    f_hi = sfpe_residual(hi, (b_hi, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star))[0]
    no_root = f_hi <= 0.0
    p_lo = (b_lo, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star)
    lo_b, hi_b, take_lo = lo, hi, False
    if not no_root:
        lo_b, hi_b, take_lo = step_bracket(p_lo, lo, hi, f_lo)
    if no_root:
        alpha = alpha_max
        beta = chord_elevation(alpha, b_hi, ax, ay, az, ux, uy, leg, planes, polygons, counts)
    elif take_lo:
        alpha, beta = lo, b_lo
    else:
        lo, hi = lo_b, hi_b
        b_mid = b_lo
        for _ in range(MAX_ITER):
            mid = 0.5 * (lo + hi)
            b_mid = chord_elevation(mid, b_mid, ax, ay, az, ux, uy, leg, planes, polygons, counts)
            p = (b_mid, E0, K, i_w, i_g, m, leg, g, theta_star, omega_star)
            if sfpe_residual(mid, p)[0] < 0.0:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-12:
                break
        alpha = 0.5 * (lo + hi)
        beta = chord_elevation(alpha, b_mid, ax, ay, az, ux, uy, leg, planes, polygons, counts)
    x, y, z = step_point_core(ax, ay, az, ux, uy, leg, alpha, beta)
    return alpha, beta, no_root, x, y, z


def select_anchor(
    support: SupportPolygon, cog: ArrayLike, xi: ArrayLike
) -> tuple[FloatArray, bool]:
    """Anchor Â0 per Fig. 4.2 and whether the DCM is over the SP.

    (a) ξ over the SP: furthest intersection of the perimeter with the ray from G through ξ;
    (b) otherwise: the closest perimeter point to ξ's ground projection. With ξ = G (at rest)
    the closest perimeter point to G is used. ``support`` must not be empty.
    """
    g = np.asarray(cog, dtype=float)
    x = np.asarray(xi, dtype=float)
    ax, ay, az, inside = select_anchor_core(
        support.vertices, float(g[0]), float(g[1]), float(x[0]), float(x[1])
    )
    return np.array([ax, ay, az]), bool(inside)


def spherical_state(
    state: CentroidalState,
    anchor: ArrayLike,
    g: float = 9.81,
    angular_momentum: AngularMomentumModel = "thesis",
) -> SphericalState:
    """(θ, ω, γ), l0, I^ω_C, I^γ_C, k^ω, k^γ and E0 of C about the anchor (eqs. 4.1–4.4)."""
    if angular_momentum not in ("thesis", "measured"):
        raise ValueError(f'angular_momentum must be "thesis" or "measured"; got {angular_momentum}')
    a = np.asarray(anchor, dtype=float)
    l0, th, om, ga, ex, ey, i_w, i_g, k_w, k_g, e0, _ = spherical_core(
        state.mass, state.com, state.com_velocity, state.angular_momentum, state.inertia,
        float(a[0]), float(a[1]), float(a[2]), g, angular_momentum == "measured",
    )  # fmt: skip
    return SphericalState(l0, th, om, ga, (ex, ey), (-ey, ex), i_w, i_g, k_w, k_g, e0)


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
    state.require_finite()
    if angular_momentum not in ("thesis", "measured"):
        raise ValueError(f'angular_momentum must be "thesis" or "measured"; got {angular_momentum}')
    a = ground.arrays()
    r = sfpe_core(
        state.mass, state.com, state.com_velocity, state.angular_momentum, state.inertia,
        support.vertices, a.planes, a.polygons, a.counts, 0.0 if b is None else float(b), g,
        alpha_max, final_theta, final_omega, angular_momentum == "measured",
    )  # fmt: skip
    return SfpeResult(
        np.array(r[0:3]), r[3], r[4], Status(r[5]), r[6], r[7], r[8], np.array(r[9:12]),
        r[12], r[13], r[14], r[15],
    )  # fmt: skip

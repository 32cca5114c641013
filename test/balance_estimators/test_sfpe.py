"""SFPE (chapter 4): anchor (Fig. 4.2), no-step point (Fig. 4.3), step equation (4.14),
checked against a simulation of the thesis's simplified spherical model."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from balance_estimators.centroidal import CentroidalState, point_mass_state
from balance_estimators.ground import FlatGround, InclinedPlane, ground_from_config
from balance_estimators.sfpe import select_anchor, sfpe, spherical_state
from balance_estimators.status import Status
from balance_estimators.support_polygon import support_polygon

G_ACC = 9.81
M_KG = 30.0
INERTIA = np.diag([2.5, 2.0, 0.8])
FOOT_CORNERS = [[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]]
FOOT = support_polygon([FOOT_CORNERS])


def _state(com: list[float], v: list[float], k: list[float] | None = None) -> CentroidalState:
    return point_mass_state(M_KG, com, v, INERTIA, k)


def _pendulum(
    theta0: float,
    omega0: float,
    k_gamma: float,
    i_w: float,
    i_g: float,
    leg: float,
    stop_at: float | None,
) -> tuple[str, float, float, float]:
    """The thesis's model in a signed chart: one rigid body pinned at the anchor,
    L = ½ I^ω θ̇² + ½ (I^γ_C + m l² sin²θ) γ² − m g l cos θ with k^γ = J(θ) γ conserved.
    Integrates until θ = stop_at (impact), C passes over the anchor (θ = 0) or θ̇ = 0;
    returns (event, θ, θ̇, γ)."""
    M = M_KG * leg * leg
    Iw = i_w + M

    def gamma(th: float) -> float:
        return k_gamma / (i_g + M * math.sin(th) ** 2)

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        th = y[0]
        g = gamma(th)
        return [
            y[1],
            (M * math.sin(th) * math.cos(th) * g * g + M_KG * G_ACC * leg * math.sin(th)) / Iw,
        ]

    events = []

    def impact(_t: float, y: np.ndarray) -> float:
        return y[0] - (stop_at if stop_at is not None else 10.0)

    def over(_t: float, y: np.ndarray) -> float:
        return y[0]

    def stop(_t: float, y: np.ndarray) -> float:
        return y[1]

    names = ("impact", "stop") if stop_at is not None else ("over", "stop")
    for e in (impact, stop) if stop_at is not None else (over, stop):
        e.terminal = True  # type: ignore[attr-defined]
        events.append(e)
    sol = solve_ivp(rhs, (0, 30.0), [theta0, omega0], events=events, rtol=1e-11, atol=1e-12)
    for name, te, ye in zip(names, sol.t_events, sol.y_events, strict=True):
        if te.size and te[0] > 1e-9:
            return name, ye[0][0], ye[0][1], gamma(ye[0][0])
    return "none", sol.y[0, -1], sol.y[1, -1], gamma(sol.y[0, -1])


def _simulate_step(
    state: CentroidalState, alpha: float, anchor: np.ndarray, u: np.ndarray
) -> tuple[str, float, float]:
    """From the current state about Â0 through impact at θ− = α to the post-impact rise about
    Â* (flat ground). Impact momenta are computed as r × p about the new foot."""
    sph = spherical_state(state, anchor)
    leg = sph.l0
    behind = float((state.com[:2] - anchor[:2]) @ u[:2]) < 0.0
    theta0 = -sph.theta if behind else sph.theta
    omega0 = -sph.omega if behind else sph.omega
    ev, th, om, ga = _pendulum(
        theta0, omega0, sph.k_gamma, sph.inertia_omega, sph.inertia_gamma, leg, alpha
    )
    assert ev == "impact", ev
    # impact: C at angle α past Â0 in the impact plane, foot lands at Â* = Â0 + 2 l sin α û
    c = np.array([leg * math.sin(alpha), leg * math.cos(alpha)])  # (u, z) relative to Â0
    a_star = np.array([2 * leg * math.sin(alpha), 0.0])
    v_in = leg * om * np.array([math.cos(alpha), -math.sin(alpha)])  # ⟂ to the leg Â0C
    r = c - a_star
    k_w = sph.inertia_omega * om + M_KG * (r[1] * v_in[0] - r[0] * v_in[1])
    M = M_KG * leg * leg
    om_plus = k_w / (sph.inertia_omega + M)
    d_minus = leg * math.sin(alpha)
    r3 = np.array([r[0], 0.0, 0.0])  # horizontal C − Â* along û
    v_perp = np.array([0.0, d_minus * ga, 0.0])  # azimuthal velocity about Â0's vertical
    k_g = sph.inertia_gamma * ga + M_KG * np.cross(r3, v_perp)[2]
    ev, th, om, _ = _pendulum(-alpha, om_plus, k_g, sph.inertia_omega, sph.inertia_gamma, leg, None)
    return ev, th, om


def test_anchor_rules_of_figure_4_2() -> None:
    """DCM over the SP → furthest perimeter intersection of the ray G→ξ; DCM outside → the
    closest perimeter point to ξ."""
    a, inside = select_anchor(FOOT, [0, 0, 0], [0.05, 0.01, 0])
    assert inside
    np.testing.assert_allclose(a, [0.1, 0.02, 0], atol=1e-12)
    a, inside = select_anchor(FOOT, [0, 0, 0], [0.3, 0.2, 0])
    assert not inside
    np.testing.assert_allclose(a, [0.1, 0.05, 0], atol=1e-12)


@pytest.mark.parametrize("vy", [0.0, 0.15])
def test_simulated_model_stops_over_the_sfpe_point(vy: float) -> None:
    """Simplified spherical model (rigid body pinned at Â0 with I^ω_C, I^γ_C), from the current
    state through impact at the computed α: C comes to rest over Ŝ. A step 2 cm shorter
    makes C go over Ŝ; 2 cm longer makes it fall back. vy ≠ 0 exercises γ, η and ψ."""
    s = _state([0.0, 0.0, 0.6], [0.9, vy, 0.0])
    r = sfpe(s, FOOT, FlatGround())
    assert r.status == Status.OK and r.step_needed and r.valid
    u3 = r.point - r.anchor
    u = u3 / np.linalg.norm(u3)
    leg = spherical_state(s, r.anchor).l0
    ev, th, om = _simulate_step(s, r.alpha, r.anchor, u)
    assert abs(th) < 2e-3 and abs(om) < 2e-2, (ev, th, om)
    d_alpha = 0.02 / (2 * leg * math.cos(r.alpha))
    assert _simulate_step(s, r.alpha - d_alpha, r.anchor, u)[0] == "over"
    assert _simulate_step(s, r.alpha + d_alpha, r.anchor, u)[0] == "stop"


def test_no_step_point_is_where_the_model_stops_with_cmp_at_anchor() -> None:
    """E0 < m g l0: the model pinned at Â0 (CMP held there) stops at horizontal distance d_min
    from Â0; that stopping point's ground projection is Ŝ (Fig. 4.3 bottom)."""
    s = _state([0.0, 0.0, 0.6], [0.25, 0.0, 0.0])
    r = sfpe(s, FOOT, FlatGround())
    assert r.status == Status.OK and not r.step_needed and r.energy < r.threshold
    sph = spherical_state(s, r.anchor)
    ev, th, _, _ = _pendulum(
        -sph.theta, -sph.omega, 0.0, sph.inertia_omega, sph.inertia_gamma, sph.l0, None
    )
    assert ev == "stop"
    stop_x = r.anchor[0] + sph.l0 * math.sin(th)
    assert r.point[0] == pytest.approx(stop_x, abs=1e-8)
    assert r.point[1] == pytest.approx(0.0, abs=1e-12)


def test_planar_case_reduces_to_the_planar_rimless_wheel_equation() -> None:
    """γ = 0: eq. (4.14) becomes m g l (1 − cos α) = ζ²(α)(E0 − m g l cos α) with
    ζ = (I^ω_C + m l² cos 2α)/(I^ω_C + m l²); solved independently with brentq."""
    s = _state([0.0, 0.0, 0.6], [1.0, 0.0, 0.0])
    r = sfpe(s, FOOT, FlatGround())
    sph = spherical_state(s, r.anchor)
    assert sph.gamma == 0.0
    leg, Iw = sph.l0, sph.inertia_omega
    M = M_KG * leg * leg
    mgl = M_KG * G_ACC * leg

    def f(a: float) -> float:
        zeta = (Iw + M * math.cos(2 * a)) / (Iw + M)
        return mgl * (1 - math.cos(a)) - zeta**2 * (r.energy - mgl * math.cos(a))

    assert r.alpha == pytest.approx(brentq(f, 1e-9, 1.2, xtol=1e-14), abs=1e-10)
    assert sph.inertia_omega == pytest.approx(INERTIA[1, 1])


def test_energy_eqs_4_1_to_4_4() -> None:
    """E0 = ½(I^ω_C + m l²)ω² + ½(I^γ_C + m l² sin²θ)γ² + m g l cos θ from (θ, ω, γ)."""
    s = _state([0.02, 0.03, 0.6], [0.4, 0.3, -0.1])
    a = np.array([0.1, 0.05, 0.0])
    sph = spherical_state(s, a)
    M = M_KG * sph.l0**2
    e = (
        0.5 * (sph.inertia_omega + M) * sph.omega**2
        + 0.5 * (sph.inertia_gamma + M * math.sin(sph.theta) ** 2) * sph.gamma**2
        + M_KG * G_ACC * sph.l0 * math.cos(sph.theta)
    )
    assert sph.energy == pytest.approx(e)
    # (θ, ω, γ) reproduce the COM velocity with no radial part dropped when v ⟂ r
    r = s.com - a
    assert sph.l0 == pytest.approx(np.linalg.norm(r))


def test_energy_exactly_at_threshold() -> None:
    """E0 = m g l0 (C behind Â0 with exactly the speed to reach the top) → AT_THRESHOLD, Ŝ = Â0."""
    leg_h, back = 0.6, 0.1
    leg = math.hypot(leg_h, back)
    # kinetic energy m g (l − h) in the ω direction (velocity ⟂ leg, in the x–z plane)
    speed = math.sqrt(2 * M_KG * G_ACC * (leg - leg_h) / (M_KG + INERTIA[1, 1] / leg**2))
    v = speed * np.array([leg_h, 0, back]) / leg
    s = _state([0.0, 0.0, leg_h], list(v))
    r = sfpe(s, FOOT, FlatGround())
    assert r.status == Status.AT_THRESHOLD and not r.step_needed
    np.testing.assert_allclose(r.point, r.anchor)


@pytest.mark.parametrize("v", [0.005, 0.01])
def test_just_past_the_threshold_the_step_grows_as_the_fourth_root_of_the_excess(v: float) -> None:
    """A point mass straight over the sole's front edge with a small forward speed v: it falls
    over the edge, gaining m g l (1 − cos α) before the impact at θ− = α, and the impact
    (ζ = cos 2α) must take that back. For small α eq. (4.14) reduces to
    (1 − 4α²)(ε + m g l α²/2) = m g l α²/2, i.e. α⁴ = ε / (2 m g l), ε = E0 − m g l = ½ m v²:
    Ŝ lies 2 l sin α ∝ √v beyond the edge (3–4 cm at a few mm/s), where the ICP is v·b
    (1–2 mm). This is why the SFPE asks for a long step whenever it asks for one at all."""
    h = 0.41
    s = point_mass_state(M_KG, [0.1, 0.0, h], [v, 0.0, 0.0], np.diag([1e-9] * 3))
    r = sfpe(s, FOOT, FlatGround())
    assert r.status == Status.OK and r.step_needed and r.valid
    eps = r.energy - r.threshold
    assert eps == pytest.approx(0.5 * M_KG * v * v, rel=1e-6)
    assert r.alpha == pytest.approx((eps / (2.0 * M_KG * G_ACC * h)) ** 0.25, rel=1e-2)
    assert r.point[0] - 0.1 == pytest.approx(2.0 * h * math.sin(r.alpha), rel=1e-6)
    assert r.point[0] - 0.1 > 10.0 * v * math.sqrt(h / G_ACC)  # ten times the ICP's offset


def test_no_root_is_reported_with_a_best_effort_point() -> None:
    """More energy than α_max absorbs → NO_ROOT, invalid, point at α = α_max, finite."""
    r = sfpe(_state([0.0, 0.0, 0.6], [8.0, 0.0, 0.0]), FOOT, FlatGround(), alpha_max=0.5)
    assert r.status == Status.NO_ROOT and not r.valid and r.alpha == pytest.approx(0.5)
    assert np.isfinite(r.point).all()


def test_degenerate_states() -> None:
    """No contact → NO_CONTACT; COM below the anchor → COM_BELOW_ANCHOR; at rest → ZERO_VELOCITY
    at G; all finite."""
    empty = support_polygon([])
    assert sfpe(_state([0, 0, 0.6], [1, 0, 0]), empty, FlatGround()).status == Status.NO_CONTACT
    below = sfpe(_state([0, 0, -0.1], [1, 0, 0]), FOOT, FlatGround())
    assert below.status == Status.COM_BELOW_ANCHOR and not below.valid
    rest = sfpe(_state([0.01, 0, 0.6], [0, 0, 0]), FOOT, FlatGround())
    assert rest.status == Status.ZERO_VELOCITY
    np.testing.assert_allclose(rest.point, [0.01, 0, 0])


def test_sloped_ground_point_lies_on_the_slope() -> None:
    """On a plane rising 10 % along x, β = atan(0.1) and Ŝ lies on the plane; uphill steps are
    shorter than on flat ground for the same state."""
    plane = InclinedPlane((0, 0, 0), (-0.1, 0, 1))
    foot = support_polygon([[[x, y, plane.height(x, y)] for x, y, _ in FOOT_CORNERS]])
    s = _state([0.0, 0.0, 0.6], [1.0, 0.0, 0.0])
    r = sfpe(s, foot, plane)
    assert r.beta == pytest.approx(math.atan(0.1))
    assert r.point[2] == pytest.approx(plane.height(r.point[0], r.point[1]), abs=1e-12)
    flat = sfpe(s, FOOT, FlatGround())
    assert r.point[0] < flat.point[0]


def _platform(x0: float) -> object:
    floor = [[-5, -5], [5, -5], [5, 5], [-5, 5]]
    top = [[x0, -2], [3, -2], [3, 2], [x0, 2]]
    return ground_from_config(
        {
            "type": "regions",
            "regions": [
                {"point": [0, 0, 0], "normal": [0, 0, 1], "polygon": floor},
                {"point": [0, 0, 0.05], "normal": [0, 0, 1], "polygon": top},
            ],
        }
    )


def test_step_onto_a_platform_lands_on_it() -> None:
    """Planar regions, a 5 cm platform from x = 0.15 m: β is the elevation of the chord Â0 → Ŝ
    (β(α), section 4.1.4); Ŝ lies on the platform and the step is shorter than on flat ground."""
    s = _state([0.0, 0.0, 0.6], [1.3, 0.0, 0.0])
    r = sfpe(s, FOOT, _platform(0.15))  # type: ignore[arg-type]
    flat = sfpe(s, FOOT, FlatGround())
    assert r.point[0] > 0.15 and r.point[2] == pytest.approx(0.05, abs=1e-9)
    assert r.beta == pytest.approx(math.atan2(0.05, r.point[0] - r.anchor[0]), abs=1e-9)
    assert r.point[0] < flat.point[0]


def test_no_consistent_landing_puts_the_step_on_the_platform_edge() -> None:
    """Platform from x = 0.3 m at 1 m/s: landing on it always calls for a shorter step (off it),
    landing before it for a longer one (onto it): eq. (4.14) with β(α) changes sign across the
    edge, so Ŝ is at the edge (within the band where the chord ends on the 5 cm step face)."""
    s = _state([0.0, 0.0, 0.6], [1.0, 0.0, 0.0])
    r = sfpe(s, FOOT, _platform(0.3))  # type: ignore[arg-type]
    assert r.valid and r.point[0] == pytest.approx(0.3, abs=0.01)


def test_walking_final_state_needs_a_shorter_step() -> None:
    """ω* > 0 (keep moving over Ŝ) needs more post-impact energy, hence a smaller α."""
    s = _state([0.0, 0.0, 0.6], [1.0, 0.0, 0.0])
    rest = sfpe(s, FOOT, FlatGround())
    walk = sfpe(s, FOOT, FlatGround(), final_omega=0.5)
    assert walk.alpha < rest.alpha


def test_measured_angular_momentum_option() -> None:
    """Rigidly rotating with the pendulum (k_C = Ĩ ω e_φ): measured = thesis form. Translating
    only (k_C = 0): the measured form has less ω-energy and predicts a shorter step."""
    com, v = [0.0, 0.0, 0.6], np.array([1.0, 0.0, 0.0])
    anchor = np.array([0.1, 0.0, 0.0])
    sph = spherical_state(_state(com, list(v)), anchor)
    k_rigid = INERTIA @ (np.array([0.0, 1.0, 0.0]) * sph.omega * -1.0)
    # e_φ = k̂ × e_ρ with e_ρ = −x̂ (C behind Â0) is −ŷ; ω about e_φ ⇒ body rate ω (−ŷ)
    rigid = _state(com, list(v), list(k_rigid))
    t = sfpe(rigid, FOOT, FlatGround())
    m = sfpe(rigid, FOOT, FlatGround(), angular_momentum="measured")
    assert m.energy == pytest.approx(t.energy, rel=1e-12) and m.alpha == pytest.approx(t.alpha)
    still = _state(com, list(v))
    t0 = sfpe(still, FOOT, FlatGround())
    m0 = sfpe(still, FOOT, FlatGround(), angular_momentum="measured")
    assert m0.energy < t0.energy and m0.alpha < t0.alpha


# Single support during a recovery step of the bundled 30 kg biped (pushed 10 N·s backwards,
# lockstep simulation, every 10 ms from 0.475 s): COM (m), v_C (m/s), k_C (N·m·s), centroidal
# inertia (kg·m²) and the stance sole. C passes within 2.6 cm of the vertical of Â0.
SWING_INERTIA = np.array([[1.419, -0.003, 0.197], [-0.003, 1.346, -0.005], [0.197, -0.005, 0.211]])
SWING_SOLE = support_polygon(
    [[[-0.09, -0.12, 0], [0.09, -0.12, 0], [0.09, -0.02, 0], [-0.09, -0.02, 0]]]
)
SWING_TRAJECTORY = [
    [-0.0413, -0.0011, 0.4162, -0.2866, -0.0150, 0.0157, 0.0500, -0.8967, -0.0229],
    [-0.0442, -0.0012, 0.4166, -0.2812, -0.0093, 0.0670, -0.0029, -0.7548, -0.0419],
    [-0.0469, -0.0013, 0.4179, -0.2716, -0.0026, 0.1768, -0.1555, -0.6705, -0.0713],
    [-0.0496, -0.0013, 0.4201, -0.2562, 0.0071, 0.2527, -0.1978, -0.6443, -0.0963],
    [-0.0521, -0.0011, 0.4229, -0.2438, 0.0213, 0.2980, -0.1064, -0.6294, -0.1158],
    [-0.0544, -0.0008, 0.4260, -0.2339, 0.0388, 0.3159, 0.0530, -0.6246, -0.1304],
    [-0.0567, -0.0003, 0.4291, -0.2277, 0.0551, 0.3012, 0.2158, -0.6129, -0.1453],
    [-0.0590, 0.0003, 0.4319, -0.2250, 0.0691, 0.2543, 0.3687, -0.5922, -0.1592],
    [-0.0612, 0.0011, 0.4340, -0.2259, 0.0807, 0.1808, 0.5042, -0.5538, -0.1717],
    [-0.0635, 0.0019, 0.4353, -0.2302, 0.0886, 0.0917, 0.5995, -0.4899, -0.1813],
    [-0.0659, 0.0028, 0.4357, -0.2372, 0.0923, 0.0015, 0.6382, -0.3932, -0.1878],
    [-0.0683, 0.0037, 0.4353, -0.2501, 0.0935, -0.0834, 0.6422, -0.2178, -0.1962],
    [-0.0709, 0.0047, 0.4340, -0.2659, 0.0944, -0.1655, 0.6412, -0.0050, -0.2075],
    [-0.0737, 0.0056, 0.4322, -0.2846, 0.0831, -0.1746, 0.4376, 0.2738, -0.2156],
    [-0.0766, 0.0064, 0.4306, -0.2925, 0.0753, -0.1467, 0.2192, 0.4115, -0.1945],
    [-0.0795, 0.0072, 0.4291, -0.3019, 0.0888, -0.1596, 0.2654, 0.5594, -0.1530],
    [-0.0824, 0.0081, 0.4279, -0.2973, 0.0919, -0.0926, -0.0583, 0.5331, -0.0721],
    [-0.0855, 0.0090, 0.4272, -0.3191, 0.0847, -0.0530, -0.4661, 0.8347, -0.0830],
    [-0.0888, 0.0098, 0.4268, -0.3400, 0.0703, -0.0301, -0.9253, 1.1142, -0.1102],
    [-0.0923, 0.0104, 0.4266, -0.3522, 0.0497, -0.0239, -1.4004, 1.2639, -0.1209],
    [-0.0958, 0.0107, 0.4262, -0.3553, 0.0252, -0.0434, -1.8407, 1.2860, -0.1033],
    [-0.0994, 0.0108, 0.4256, -0.3557, -0.0011, -0.0875, -2.2516, 1.2702, -0.0925],
    [-0.1029, 0.0107, 0.4243, -0.3577, -0.0245, -0.1578, -2.5795, 1.2816, -0.1066],
    [-0.1065, 0.0104, 0.4223, -0.3607, -0.0370, -0.2388, -2.7566, 1.3113, -0.1179],
    [-0.1102, 0.0100, 0.4194, -0.3682, -0.0375, -0.3186, -2.7813, 1.3945, -0.1270],
    [-0.1139, 0.0096, 0.4158, -0.3757, -0.0297, -0.3905, -2.7086, 1.4665, -0.1287],
]


def _swing_points(model: str) -> list[tuple[np.ndarray, float, float]]:
    out = []
    for row in SWING_TRAJECTORY:
        s = point_mass_state(30.0, row[0:3], row[3:6], SWING_INERTIA, row[6:9])
        r = sfpe(s, SWING_SOLE, FlatGround(), angular_momentum=model)  # type: ignore[arg-type]
        assert r.status == Status.OK and r.step_needed
        out.append((r.point, r.energy - r.threshold, r.alpha))
    return out


def test_measured_model_is_continuous_on_a_recorded_swing() -> None:
    """Regression: with the measured k_A the SFPE point moves < 10 cm per 10 ms through the
    single-support phase of a recorded recovery step, E0 − m g l0 stays within ±1 J (no
    fictitious energy), and Ŝ is never the anchor (α > 0)."""
    pts = _swing_points("measured")
    jumps = [float(np.linalg.norm(b[0][:2] - a[0][:2])) for a, b in itertools.pairwise(pts)]
    assert max(jumps) < 0.10, jumps
    assert all(abs(e) < 1.0 and a > 0.0 for _, e, a in pts)


def test_thesis_yaw_coupling_diverges_near_the_anchor_vertical() -> None:
    """The thesis's rigid-body k^γ (eq. 4.2) makes the body yaw at the azimuth rate γ = v_φ/ρ,
    so ½ I^γ_C γ² diverges as C passes beside the vertical of Â0 (ρ → 0): on the recorded swing
    E0 − m g l0 reaches > 10 J where the measured momentum gives < 1 J, and Ŝ jumps back
    towards Â0 (α falls by > 0.2 rad in one 10 ms sample; it collapsed onto Â0 itself until
    the impact was required to be reachable, T^ω_− ≥ 0) — why the gait runner uses
    ``angular_momentum="measured"``."""
    thesis = _swing_points("thesis")
    measured = _swing_points("measured")
    assert max(e for _, e, _ in thesis) > 10.0 > 1.0 > max(e for _, e, _ in measured)
    alphas = [a for _, _, a in thesis]
    assert max(a - b for a, b in itertools.pairwise(alphas)) > 0.2


def test_dcm_over_the_sp_with_com_beyond_an_edge_is_the_no_step_case() -> None:
    """C beyond the back edge moving onto the foot with ξ over the SP and E0 < m g l0 about the
    far edge (Fig. 4.2a): no step; Ŝ is the no-step point (Fig. 4.3) on Â0 → G, not Â0, and it
    is continuous with the no-step point of C just inside the edge."""
    beyond = sfpe(_state([-0.105, 0.0, 0.6], [0.45, 0.0, 0.0]), FOOT, FlatGround())
    inside = sfpe(_state([-0.095, 0.0, 0.6], [0.45, 0.0, 0.0]), FOOT, FlatGround())
    for r in (beyond, inside):
        assert r.status == Status.OK and not r.step_needed and r.energy < r.threshold
        assert r.anchor[0] == pytest.approx(0.1)
    assert beyond.point[0] < 0.1 - 1e-3
    assert abs(beyond.point[0] - inside.point[0]) < 0.02


def test_thesis_t_gamma_is_unbounded_as_rho_vanishes_measured_is_bounded() -> None:
    """Constructed state: C at horizontal distance ρ from the vertical of Â0, moving sideways
    (v_φ = v) with no spin of its own (k_C = 0). Eq. (4.2) sets k^γ = (I^γ_C + m l² sin²θ) γ
    with γ = v_φ/ρ, i.e. the body is assumed to yaw with C's azimuth rate, so
    T^γ = k²/(2 J) → ½ I^γ_C v²/ρ² without bound as ρ → 0 (fictitious energy: the body does
    not yaw). The measured k^γ = k_C,z + m (r × v)_z = m ρ v gives T^γ = (mρv)²/(2(I^γ_C + mρ²))
    ≤ ½ m v², continuous and → 0 with ρ; E0 stays the physical ½ m v² + m g h at most."""
    v, h = 0.3, 0.6
    anchor = np.zeros(3)
    prev = None
    for rho in np.geomspace(0.1, 1e-6, 6):
        s = _state([rho, 0.0, h], [0.0, v, 0.0])
        out = {}
        for model in ("thesis", "measured"):
            sph = spherical_state(s, anchor, G_ACC, model)  # type: ignore[arg-type]
            j = sph.inertia_gamma + M_KG * sph.l0**2 * math.sin(sph.theta) ** 2
            out[model] = (sph.k_gamma**2 / (2.0 * j), sph.energy)
        t_th, e_th = out["thesis"]
        t_me, e_me = out["measured"]
        i_g = INERTIA[2, 2]
        assert t_th == pytest.approx(0.5 * (i_g + M_KG * rho**2) * (v / rho) ** 2, rel=1e-9)
        assert t_me == pytest.approx((M_KG * rho * v) ** 2 / (2 * (i_g + M_KG * rho**2)), rel=1e-9)
        assert e_th >= t_th  # the fictitious T^γ is all in E0, the energy eq. (4.14) absorbs
        assert t_me <= 0.5 * M_KG * v**2 and e_me <= 0.5 * M_KG * v**2 + M_KG * G_ACC * h + 1e-9
        if prev is not None:  # ρ shrinks 10x per row: thesis T^γ grows ~100x, measured shrinks
            assert t_th > 50.0 * prev[0] and t_me < prev[1]
        prev = (t_th, t_me)
    assert prev is not None and prev[0] > 1e9 and prev[1] < 1e-6  # J, at ρ = 1 µm


def test_a_strong_push_finds_the_root_below_the_zero_of_zeta() -> None:
    """Point mass, l = 0.9 m: past α = π/4 (ζ = 0, eq. 4.8) ζ² grows again and a second,
    spurious root appears; the residual was only checked at α_max = 1.2, so from v ≈ 3.25 m/s
    on it was negative there and the SFPE said NO_ROOT although the step at the first root
    (< π/4) absorbs the energy exactly."""
    from balance_estimators.sfpe import sfpe_residual, solve_step_alpha, zeta_zero_alpha

    m, leg, g = 40.0, 0.9, 9.81
    assert zeta_zero_alpha(0.0, m, leg) == pytest.approx(math.pi / 4)
    for v in (2.0, 3.25, 4.0, 6.0):
        E0 = 0.5 * m * v * v + m * g * leg
        p = (0.0, E0, 0.0, 0.0, 1.0, m, leg, g, 0.0, 0.0)
        alpha, no_root = solve_step_alpha(E0, 0.0, 0.0, 1.0, m, leg, g, 0.0, 0.0, 1.2)
        first = brentq(lambda a, p=p: sfpe_residual(a, p)[0], 1e-6, math.pi / 4)
        assert not no_root and alpha == pytest.approx(first, abs=1e-9) and alpha < math.pi / 4


def test_the_point_does_not_jump_onto_the_anchor_where_the_impact_is_unreachable() -> None:
    """A COM near a corner anchor, thesis momenta: at α_lo = 0 the residual is positive only
    because the pre-impact energy T^ω_− (eq. 4.6) is negative there (the body cannot reach
    that impact); Ŝ was Â0 itself at x = 0.0888 m and 0.6 m away at x = 0.0885 m. Now the
    first root where f rises through 0 is taken: the point moves < 2 cm between them."""
    inertia = np.diag([2.0, 3.0, 1.0])
    sole = support_polygon(
        [np.array([[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]])]
    )
    points = []
    for x in (0.0885, 0.0888, 0.089):
        s = point_mass_state(
            50.0, [x, 0.01, 0.85], [0.3, 0.2, 0.0], inertia, inertia @ np.array([0, 0.2, 0])
        )
        r = sfpe(s, sole, FlatGround(), angular_momentum="thesis")
        assert r.status == Status.OK and r.step_needed and r.alpha > 0.25
        points.append(r.point)
    assert max(float(np.linalg.norm(b[:2] - a[:2])) for a, b in itertools.pairwise(points)) < 0.02


def test_at_rest_outside_the_support_is_the_limit_of_a_slow_fall() -> None:
    """A COM at rest beyond the sole's edge: the same point as for a tiny velocity either
    way (it returned the ground point G, 5 cm from the v → 0 limit)."""
    inertia = np.diag([2.0, 3.0, 1.0])
    sole = support_polygon(
        [np.array([[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]])]
    )
    points = []
    for v in (-1e-6, 0.0, 1e-6):
        s = point_mass_state(30.0, [-0.15, 0.0, 0.8], [v, 0.0, 0.0], inertia, np.zeros(3))
        r = sfpe(s, sole, FlatGround())
        assert r.step_needed
        points.append(r.point)
    assert max(float(np.linalg.norm(b[:2] - a[:2])) for a, b in itertools.pairwise(points)) < 1e-3

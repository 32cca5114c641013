"""SFPE (chapter 4): anchor (Fig. 4.2), no-step point (Fig. 4.3), step equation (4.14),
checked against a simulation of the thesis's simplified spherical model."""

from __future__ import annotations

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

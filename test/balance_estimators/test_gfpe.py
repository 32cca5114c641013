"""GFPE as characterized in sections 2.2.2, 3.1 and 4.2: plane ∥ v_C, anchor = COP projected
into it, point-mass rimless wheel predicted by energy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from balance_estimators.centroidal import point_mass_state
from balance_estimators.gfpe import gfpe
from balance_estimators.ground import FlatGround
from balance_estimators.status import Status
from balance_estimators.support_polygon import support_polygon

G_ACC = 9.81
FOOT = support_polygon([[[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]]])


def _rotate(
    theta0: float, omega0: float, leg: float, stop_at: float | None
) -> tuple[str, float, float]:
    """Point mass on a rigid leg about a fixed foot: θ̈ = (g/l) sin θ; stops at θ = stop_at
    (impact), or when C passes over the foot (θ = 0) or stops (θ̇ = 0)."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], G_ACC / leg * math.sin(y[0])]

    def impact(_t: float, y: np.ndarray) -> float:
        return y[0] - (stop_at or 0.0)

    def over(_t: float, y: np.ndarray) -> float:
        return y[0]

    def stop(_t: float, y: np.ndarray) -> float:
        return y[1]

    first = impact if stop_at is not None else over
    for e in (first, stop):
        e.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0, 30.0), [theta0, omega0], events=[first, stop], rtol=1e-11, atol=1e-12)
    name = "impact" if stop_at is not None else "over"
    for n, te, ye in zip((name, "stop"), sol.t_events, sol.y_events, strict=True):
        if te.size and te[0] > 1e-9:
            return n, ye[0][0], ye[0][1]
    return "none", sol.y[0, -1], sol.y[1, -1]


def test_plane_and_anchor() -> None:
    """The plane contains C and is parallel to v_C,h; the anchor is the orthogonal projection of
    the COP into it (A − P ∥ n̂, (A − C)·n̂ = 0)."""
    s = point_mass_state(30.0, [0.0, 0.01, 0.6], [0.6, 0.3, 0.0])
    cop = np.array([0.03, -0.02, 0.0])
    r = gfpe(s, cop, FOOT, FlatGround())
    n = r.plane_normal
    assert float(n @ np.array([0.6, 0.3, 0.0])) == pytest.approx(0.0, abs=1e-15)
    assert float(n @ (r.anchor - s.com)) == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(np.cross(r.anchor - cop, n)) == pytest.approx(0.0, abs=1e-15)


def test_point_mass_model_ignores_inertia_and_spin() -> None:
    """The GFPE neglects rotational inertia: Ĩ_C and k_C do not move the point."""
    a = point_mass_state(30.0, [0, 0, 0.6], [1.0, 0.2, 0])
    b = point_mass_state(30.0, [0, 0, 0.6], [1.0, 0.2, 0], np.diag([3.0, 2, 1]), [0.5, -1, 2])
    pa = gfpe(a, [0.05, 0, 0], FOOT, FlatGround()).point
    pb = gfpe(b, [0.05, 0, 0], FOOT, FlatGround()).point
    np.testing.assert_allclose(pa, pb)


def test_simulated_rimless_wheel_comes_to_rest_over_the_point() -> None:
    """Pure rotation about A to θ− = α, impact (ω₊ = cos 2α ω₋ for a point mass, from angular
    momentum about the new foot), free rise: C stops over the GFPE point; ±2 cm misses."""
    s = point_mass_state(30.0, [0.0, 0.0, 0.6], [1.0, 0.0, 0.0])
    cop = np.array([0.05, 0.0, 0.0])
    r = gfpe(s, cop, FOOT, FlatGround())
    assert r.status == Status.OK and r.step_needed
    leg = math.hypot(0.05, 0.6)
    theta0 = -math.atan2(0.05, 0.6)
    omega0 = 1.0 * math.cos(theta0) / leg

    def run(alpha: float) -> tuple[str, float, float]:
        ev, _, om = _rotate(theta0, omega0, leg, alpha)
        assert ev == "impact"
        return _rotate(-alpha, math.cos(2 * alpha) * om, leg, None)

    _, th, om = run(r.alpha)
    assert abs(th) < 2e-3 and abs(om) < 2e-2
    np.testing.assert_allclose(r.point, [0.05 + 2 * leg * math.sin(r.alpha), 0, 0], atol=1e-12)
    d = 0.02 / (2 * leg * math.cos(r.alpha))
    assert run(r.alpha - d)[0] == "over" and run(r.alpha + d)[0] == "stop"


def test_no_step_point_defined_like_the_sfpe() -> None:
    """E0 ≤ m g l: the point is on A → G at d_min = sqrt(l² − (E0/mg)²) from A (section 4.2),
    which is where the point mass pinned at A stops."""
    s = point_mass_state(30.0, [0.0, 0.0, 0.6], [0.2, 0.0, 0.0])
    cop = np.array([0.05, 0.0, 0.0])
    r = gfpe(s, cop, FOOT, FlatGround())
    assert not r.step_needed and r.energy < r.threshold
    leg = math.hypot(0.05, 0.6)
    ev, th, _ = _rotate(
        -math.atan2(0.05, 0.6), 0.2 * math.cos(math.atan2(0.05, 0.6)) / leg, leg, None
    )
    assert ev == "stop"
    assert r.point[0] == pytest.approx(0.05 + leg * math.sin(th), abs=1e-8)


def test_degenerate_states() -> None:
    """No horizontal velocity → ZERO_VELOCITY at G; no COP and no contact → NO_CONTACT."""
    r = gfpe(point_mass_state(30, [0, 0, 0.6], [0, 0, 0.1]), [0, 0, 0], FOOT, FlatGround())
    assert r.status == Status.ZERO_VELOCITY
    r = gfpe(point_mass_state(30, [0, 0, 0.6], [1, 0, 0]), None, support_polygon([]), FlatGround())
    assert r.status == Status.NO_CONTACT and not r.valid

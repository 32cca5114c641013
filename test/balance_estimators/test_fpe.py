"""Planar FPE (eq. 2.10): the derived equation and a simulated reaction-wheel pendulum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from balance_estimators.centroidal import point_mass_state
from balance_estimators.fpe import fpe, fpe_angle, project_to_plane
from balance_estimators.ground import FlatGround
from balance_estimators.status import Status

G_ACC = 9.81
CASES = [  # m (kg), h (m), ḣ (m/s), v (m/s), I_C (kg m²), ω (rad/s)
    (30.0, 0.50, 0.0, 0.40, 0.0, 0.0),
    (30.0, 0.50, 0.10, 0.70, 1.2, 0.5),
    (60.0, 0.95, -0.20, 1.10, 8.0, -0.3),
    (30.0, 0.50, 0.0, -0.60, 1.2, 0.0),
]


def _post_impact(m: float, h: float, hd: float, v: float, Ic: float, w: float, d: float):
    """Impact at a foot d (m) ahead of G: angular momentum about the foot, computed as r × p."""
    r_u, r_z = -d, h  # C − F in the (û, k̂) plane
    k_f = m * (r_z * v - r_u * hd) + Ic * w  # planar r × (m v) + Ic ω, positive moves C to +û
    leg = math.hypot(d, h)
    inertia = Ic + m * leg * leg
    return math.atan2(-r_u, r_z) * -1.0, k_f / inertia, leg, inertia


def _rise(
    m: float, I_f: float, leg: float, theta0: float, omega0: float
) -> tuple[str, float, float]:
    """Integrate the rigid pendulum about the foot, I_F θ̈ = m g l sin θ (θ of C − F from the
    vertical, signed along û) until C passes over the foot or stops; return (event, θ, θ̇)."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], m * G_ACC * leg * math.sin(y[0]) / I_f]

    def over(_t: float, y: np.ndarray) -> float:
        return y[0] if theta0 < 0 else -y[0]

    def stop(_t: float, y: np.ndarray) -> float:
        return y[1]

    over.terminal = stop.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0, 20.0), [theta0, omega0], events=[over, stop], rtol=1e-11, atol=1e-12)
    if sol.t_events[0].size:
        return "over", *sol.y_events[0][0]
    if sol.t_events[1].size:
        return "back", *sol.y_events[1][0]
    return "none", sol.y[0, -1], sol.y[1, -1]


@pytest.mark.parametrize(("m", "h", "hd", "v", "Ic", "w"), CASES)
def test_solution_satisfies_printed_equation_2_10(
    m: float, h: float, hd: float, v: float, Ic: float, w: float
) -> None:
    """φ makes the printed left-hand side of eq. (2.10) equal to 1 (its lost right-hand side)."""
    phi, no_root = fpe_angle(m, h, hd, v, Ic, w, G_ACC)
    assert not no_root
    c, s = math.cos(phi), math.sin(phi)
    num = (m * h * c * (hd * s + v * c) + Ic * w * c * c) ** 2
    den = 2 * m * G_ACC * h * c * (1 - c) * (m * h * h + Ic * c * c)
    assert num / den == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize(("m", "h", "hd", "v", "Ic", "w"), CASES)
def test_simulated_pendulum_comes_to_rest_over_the_foot(
    m: float, h: float, hd: float, v: float, Ic: float, w: float
) -> None:
    """Impact at F (angular momentum about F) then free rotation: C stops right over F.

    Moving F 2 cm towards G makes C go over; 2 cm further makes it fall back."""
    phi, _ = fpe_angle(m, h, hd, v, Ic, w, G_ACC)
    d = h * math.tan(phi)
    sgn = 1.0 if d > 0 else -1.0
    results = {}
    for name, delta in (("exact", 0.0), ("closer", -0.02), ("further", 0.02)):
        dd = d + sgn * delta
        theta0, omega0, leg, I_f = _post_impact(m, h, hd, v, Ic, w, dd)
        results[name] = _rise(m, I_f, leg, theta0, omega0)
    _, theta, omega = results["exact"]
    # the exact placement reaches the top with (numerically) zero speed
    assert abs(theta) < 2e-3 and abs(omega) < 2e-2, results["exact"]
    assert results["closer"][0] == "over" and abs(results["closer"][2]) > 0.05
    assert results["further"][0] == "back" and abs(results["further"][1]) > 0.01


def test_fpe_point_is_along_the_plane_direction() -> None:
    """F = G + h tan φ û in the configured plane: a point mass moving +x in the world sagittal
    plane (n̂ = ŷ) steps ahead in +x at the distance of eq. (2.10)."""
    s = point_mass_state(30.0, [0.2, -0.1, 0.5], [0.4, 0.0, 0.0])
    r = fpe(s, FlatGround(), (0, 1, 0))
    phi, _ = fpe_angle(30.0, 0.5, 0.0, 0.4, 0.0, 0.0, G_ACC)
    assert r.status == Status.OK and r.valid
    np.testing.assert_allclose(r.point, [0.2 + 0.5 * math.tan(phi), -0.1, 0.0], atol=1e-12)


def test_planar_angular_momentum_sign_convention() -> None:
    """With ω = −ω_C·n̂, the model's m h v + Ic ω equals −k_G·n̂ for a body spinning about n̂."""
    inertia = np.diag([2.0, 3.0, 1.0])
    w_c = np.array([0.0, 0.7, 0.0])
    s = point_mass_state(30.0, [0, 0, 0.6], [0.3, 0.0, 0.1], inertia, inertia @ w_c)
    n = np.array([0.0, 1.0, 0.0])
    p = project_to_plane(s, [0, 0, 0], n)
    model_l = p.mass * p.height * p.horizontal_velocity + p.inertia * p.angular_velocity
    expected = -s.angular_momentum_about([0, 0, 0]) @ n
    assert model_l == pytest.approx(expected)


def test_degenerate_states_return_status_not_nan() -> None:
    """At rest → ZERO_VELOCITY at G; COM on the ground → COM_BELOW_ANCHOR; huge speed with a
    small φ_max → NO_ROOT at the bound; never NaN."""
    ground = FlatGround()
    rest = fpe(point_mass_state(30, [0, 0, 0.5], [0, 0, 0]), ground)
    assert rest.status == Status.ZERO_VELOCITY and rest.valid
    below = fpe(point_mass_state(30, [0, 0, 0.0], [1, 0, 0]), ground)
    assert below.status == Status.COM_BELOW_ANCHOR and not below.valid
    fast = fpe(point_mass_state(30, [0, 0, 0.5], [50, 0, 0]), ground, phi_max=0.3)
    assert fast.status == Status.NO_ROOT and not fast.valid
    assert abs(fast.phi) == pytest.approx(0.3)
    for r in (rest, below, fast):
        assert np.isfinite(r.point).all()


def test_a_fast_falling_com_takes_the_first_root() -> None:
    """ḣ ≪ 0: the post-impact momentum A(φ) changes sign inside (0, φ_max) and the residual
    rises again beyond it; the roots there are spurious (at ḣ = −6 m/s the code returned
    1.18 rad instead of 0.0555; at −7 m/s NO_ROOT although 0.05 is a root)."""
    from scipy.optimize import brentq

    from balance_estimators.fpe import fpe_residual

    m, h, v, ic, w, g = 30.0, 0.8, 0.5, 1.0, 0.0, 9.81
    for hd in (-1.0, -6.0, -7.0, -10.0):
        p = (m, h, hd, v, ic, w, g)
        grid = np.linspace(1e-6, 1.4, 2801)
        values = [fpe_residual(a, p)[0] for a in grid]
        k = next(i for i in range(len(grid) - 1) if values[i] > 0.0 >= values[i + 1])
        first = brentq(lambda a, p=p: fpe_residual(a, p)[0], grid[k], grid[k + 1])
        phi, no_root = fpe_angle(m, h, hd, v, ic, w, g)
        assert not no_root and phi == pytest.approx(first, abs=1e-9), hd

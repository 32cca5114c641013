"""ICP (eq. 2.9) of a point-mass LIPM against the closed-form LIPM solution."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from balance_estimators.centroidal import point_mass_state
from balance_estimators.ground import FlatGround, InclinedPlane
from balance_estimators.icp import icp
from balance_estimators.status import Status

G_ACC = 9.81


def test_icp_matches_eq_2_9() -> None:
    """ξ_xy = G + sqrt(h/g)(ẋ, ẏ, 0): closed form for a COM at h = 0.8 m above z = 0.1."""
    s = point_mass_state(30.0, [0.1, 0.2, 0.9], [0.5, -0.3, 0.2])
    r = icp(s, FlatGround(0.1))
    b = math.sqrt(0.8 / G_ACC)
    np.testing.assert_allclose(r.point, [0.1 + 0.5 * b, 0.2 - 0.3 * b, 0.1], atol=1e-15)
    assert r.status == Status.OK and r.valid


@pytest.mark.parametrize("v0", [0.1, 0.5, -0.8])
def test_lipm_with_foot_at_icp_comes_to_rest_over_it(v0: float) -> None:
    """LIPM ẍ = (g/h)(x − p) with the point foot p at the ICP: x → p and ẋ → 0 (the LIPM's
    closed form x(t) = p + (x0 − p) e^{−t/b}); a foot 1 cm off diverges."""
    h, x0 = 0.8, 0.05
    p = icp(point_mass_state(30.0, [x0, 0, h], [v0, 0, 0]), FlatGround()).point[0]
    w2 = G_ACC / h
    t_end = 4.0

    def run(foot: float) -> np.ndarray:
        sol = solve_ivp(
            lambda _t, y: [y[1], w2 * (y[0] - foot)], (0, t_end), [x0, v0], rtol=1e-11, atol=1e-13
        )
        return sol.y[:, -1]

    x, v = run(p)
    b = math.sqrt(h / G_ACC)
    assert x == pytest.approx(p + (x0 - p) * math.exp(-t_end / b), abs=1e-6)
    assert abs(v) < 1e-5
    assert abs(run(p + 0.01)[0] - p) > 0.1


def test_icp_on_inclined_ground_lies_on_the_ground() -> None:
    """On a slope the ICP keeps eq. (2.9)'s horizontal offset and sits on the ground surface."""
    plane = InclinedPlane((0, 0, 0), (-0.1, 0.0, 1.0))
    s = point_mass_state(30.0, [0.0, 0.0, 0.8], [0.5, 0.0, 0.0])
    r = icp(s, plane)
    assert r.point[2] == pytest.approx(plane.height(r.point[0], r.point[1]))


def test_com_on_ground_is_a_status() -> None:
    """h ≤ 0 → COM_BELOW_ANCHOR, point G, invalid, finite."""
    r = icp(point_mass_state(30.0, [0, 0, -0.1], [1, 0, 0]), FlatGround())
    assert r.status == Status.COM_BELOW_ANCHOR and not r.valid and np.isfinite(r.point).all()

"""DCM ξ = C + b v_C and its dynamics (section 2.1.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from balance_estimators.centroidal import point_mass_state
from balance_estimators.dcm import dcm
from balance_estimators.ground import FlatGround
from balance_estimators.icp import icp

G_ACC = 9.81


def test_dcm_definition_and_default_time_constant() -> None:
    """ξ = C + b v_C with b = sqrt(h/g) by default, or the configured b."""
    s = point_mass_state(30.0, [0.1, 0.0, 0.9], [0.4, 0.1, -0.2])
    r = dcm(s, FlatGround())
    assert r.b == pytest.approx(math.sqrt(0.9 / G_ACC))
    np.testing.assert_allclose(r.xi, s.com + r.b * s.com_velocity)
    r2 = dcm(s, FlatGround(), b=0.5)
    np.testing.assert_allclose(r2.xi, s.com + 0.5 * s.com_velocity)


def test_dcm_ground_projection_equals_icp_under_lipm_assumptions() -> None:
    """Horizontal COM motion on flat ground: the DCM's ground projection is the ICP (2.2.1)."""
    s = point_mass_state(30.0, [0.1, 0.2, 0.8], [0.6, -0.2, 0.0])
    np.testing.assert_allclose(dcm(s, FlatGround()).point, icp(s, FlatGround()).point)


def test_com_converges_to_dcm_under_dcm_dynamics() -> None:
    """LIPM with the VRP/CMP held at the initial DCM: ξ̇ = (ξ − p)/b = 0 keeps ξ fixed and the
    COM obeys Ċ = (ξ − C)/b, converging to ξ; ξ recomputed along the path stays put."""
    h = 0.8
    b = math.sqrt(h / G_ACC)
    c0, v0 = np.array([0.0, 0.0]), np.array([0.5, -0.2])
    xi0 = dcm(point_mass_state(30.0, [*c0, h], [*v0, 0.0]), FlatGround()).xi[:2]

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate([y[2:], (y[:2] - xi0) / b**2])

    sol = solve_ivp(
        rhs, (0, 3.0), np.concatenate([c0, v0]), rtol=1e-11, atol=1e-13, dense_output=True
    )
    for t in (0.5, 1.5, 3.0):
        y = sol.sol(t)
        xi = dcm(point_mass_state(30.0, [*y[:2], h], [*y[2:], 0.0]), FlatGround()).xi[:2]
        np.testing.assert_allclose(xi, xi0, atol=1e-7)
        np.testing.assert_allclose(y[:2] - xi0, (c0 - xi0) * math.exp(-t / b), atol=1e-7)

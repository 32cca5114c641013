"""Support polygon geometry and the COP (section 2.1.2)."""

from __future__ import annotations

import numpy as np
import pytest

from balance_estimators.support_polygon import (
    Stance,
    convex_hull_xy,
    cop_from_wrenches,
    sole_points_from_mjcf,
    stance_of,
    support_polygon,
)

SQUARE = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]


def test_hull_of_two_feet_is_ccw_and_drops_interior_points() -> None:
    """The hull of two 4-corner soles has the 4 outer corners, counter-clockwise."""
    left = [[-0.1, 0.05, 0], [0.1, 0.05, 0], [0.1, 0.15, 0], [-0.1, 0.15, 0]]
    right = [[-0.1, -0.15, 0], [0.1, -0.15, 0], [0.1, -0.05, 0], [-0.1, -0.05, 0]]
    sp = support_polygon([left, right], Stance.DOUBLE)
    v = sp.vertices
    assert v.shape == (4, 3)
    area = 0.5 * sum(v[i, 0] * v[(i + 1) % 4, 1] - v[(i + 1) % 4, 0] * v[i, 1] for i in range(4))
    assert area == pytest.approx(0.2 * 0.3)


def test_degenerate_hulls() -> None:
    """One point stays a point, collinear points become a segment, duplicates collapse."""
    assert convex_hull_xy([[1, 1]]).shape == (1, 2)
    seg = convex_hull_xy([[0, 0], [1, 1], [2, 2], [1, 1]])
    np.testing.assert_allclose(seg, [[0, 0], [2, 2]])
    sp = support_polygon([[[0, 0, 0]], [[1, 0, 0]]])
    assert sp.signed_distance([0.5, 0.5, 0]) == pytest.approx(0.5)
    assert support_polygon([]).empty


def test_signed_distance_and_closest_point() -> None:
    """Inside is negative, outside positive; the closest point lies on the nearest edge."""
    sp = support_polygon([SQUARE])
    assert sp.signed_distance([0.5, 0.25, 0]) == pytest.approx(-0.25)
    p, d = sp.closest_point([2.0, 0.5, 0])
    np.testing.assert_allclose(p, [1, 0.5, 0])
    assert d == pytest.approx(1.0)
    p, d = sp.closest_point([2.0, 2.0, 0])
    np.testing.assert_allclose(p, [1, 1, 0])


def test_ray_exit_is_the_furthest_perimeter_intersection() -> None:
    """From inside, the ray exits through one edge; from outside through the far edge; a miss
    is None."""
    sp = support_polygon([SQUARE])
    np.testing.assert_allclose(sp.ray_exit([0.5, 0.5, 0], [1, 1, 0]), [1, 1, 0])
    np.testing.assert_allclose(sp.ray_exit([-1, 0.5, 0], [1, 0, 0]), [1, 0.5, 0])
    assert sp.ray_exit([-1, 0.5, 0], [-1, 0, 0]) is None


def test_cop_from_wrenches_balances_the_moment() -> None:
    """Two vertical forces 100 N and 300 N at y = ±0.1 → COP at y = −0.05 (force-weighted);
    an ankle torque τ_y = −5 N·m on a 100 N foot moves the COP +5 cm in x."""
    cop, ok = cop_from_wrenches(
        [[0, 0.1, 0], [0, -0.1, 0]], [[0, 0, 100], [0, 0, 300]], np.zeros((2, 3)), 0.0
    )
    assert ok
    np.testing.assert_allclose(cop, [0, -0.05, 0], atol=1e-15)
    cop, ok = cop_from_wrenches([[0, 0, 0]], [[0, 0, 100]], [[0, -5.0, 0]], 0.0)
    np.testing.assert_allclose(cop, [0.05, 0, 0], atol=1e-15)
    _, ok = cop_from_wrenches([[0, 0, 0]], [[0, 0, 0.1]], [[0, 0, 0]], 0.0)
    assert not ok


def test_stance_and_sole_from_model(biped_path) -> None:  # type: ignore[no-untyped-def]
    """Stance codes match BalanceEstimate; the biped's sole is its 18 × 10 cm box bottom."""
    assert stance_of(False, False) == Stance.NONE and stance_of(True, True) == Stance.DOUBLE
    sole = sole_points_from_mjcf(biped_path, "left_foot")
    assert sole.shape == (4, 3)
    np.testing.assert_allclose(np.ptp(sole[:, 0]), 0.18, atol=1e-9)
    np.testing.assert_allclose(np.ptp(sole[:, 1]), 0.10, atol=1e-9)

"""Quintic splines: boundary conditions, clamping, SO(3) interpolation (thesis section 3.2)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.errors import ConfigError
from balance_estimators.gait.spline import (
    PoseSample,
    PoseSpline,
    QuinticSpline,
    RotationSpline,
)

finite = st.floats(-2.0, 2.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(p0=finite, v0=finite, a0=finite, p1=finite, v1=finite, a1=finite, T=st.floats(0.05, 3.0))
def test_quintic_meets_all_six_boundary_conditions(p0, v0, a0, p1, v1, a1, T):
    """p, ṗ, p̈ equal the requested values at both ends (the six quintic conditions)."""
    s = QuinticSpline.through([p0], [p1], T, v0=[v0], a0=[a0], v1=[v1], a1=[a1])
    start, end = s.sample(0.0), s.sample(T)
    np.testing.assert_allclose(
        [start.position[0], start.velocity[0], start.acceleration[0]], [p0, v0, a0], atol=1e-9
    )
    np.testing.assert_allclose(
        [end.position[0], end.velocity[0], end.acceleration[0]], [p1, v1, a1], atol=1e-7
    )


def test_quintic_derivatives_are_consistent_with_finite_differences():
    """The returned velocity and acceleration are the time derivatives of the position."""
    s = QuinticSpline.through([0.0, 1.0, -1.0], [0.3, -0.2, 0.5], 0.7, v0=[0.1, 0.0, 0.2])
    t, h = 0.31, 1e-6
    fd_v = (s.sample(t + h).position - s.sample(t - h).position) / (2 * h)
    fd_a = (s.sample(t + h).velocity - s.sample(t - h).velocity) / (2 * h)
    np.testing.assert_allclose(s.sample(t).velocity, fd_v, atol=1e-6)
    np.testing.assert_allclose(s.sample(t).acceleration, fd_a, atol=1e-5)


def test_rest_to_rest_quintic_is_the_minimum_jerk_profile():
    """Rest-to-rest: p(T/2) is the midpoint and the peak speed is 15/8 · Δp / T."""
    s = QuinticSpline.through([0.0], [1.0], 2.0)
    assert s.sample(1.0).position[0] == pytest.approx(0.5)
    assert s.sample(1.0).velocity[0] == pytest.approx(15.0 / 8.0 / 2.0)


def test_spline_holds_its_end_state_outside_its_interval():
    """Before the start it returns the start sample; after the end the goal (clamped time)."""
    s = QuinticSpline.through([1.0], [2.0], 0.5, start_time=3.0)
    assert s.sample(0.0).position[0] == pytest.approx(1.0)
    assert s.sample(10.0).position[0] == pytest.approx(2.0)
    assert s.sample(10.0).velocity[0] == pytest.approx(0.0)


def test_non_positive_duration_is_a_config_error():
    """A zero duration is rejected with a ConfigError that names the unit."""
    with pytest.raises(ConfigError, match="seconds"):
        QuinticSpline.through([0.0], [1.0], 0.0)


def test_rotation_spline_follows_the_geodesic_and_its_angular_velocity():
    """R(t) goes from R0 to R1; ω is the world-frame derivative: Ṙ Rᵀ = [ω]×."""
    R0 = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    R1 = pin.rpy.rpyToMatrix(-0.3, 0.4, 1.2)
    rs = RotationSpline.between(R0, R1, 1.0)
    np.testing.assert_allclose(rs.sample(0.0)[0], R0, atol=1e-12)
    np.testing.assert_allclose(rs.sample(1.0)[0], R1, atol=1e-9)
    t, h = 0.4, 1e-6
    Rp, Rm = rs.sample(t + h)[0], rs.sample(t - h)[0]
    Rdot = (Rp - Rm) / (2 * h)
    W = Rdot @ rs.sample(t)[0].T
    omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(rs.sample(t)[1], omega_fd, atol=1e-5)


def test_yaw_interpolation_takes_the_short_way_round():
    """Yaw from +170° to −170° passes through 180°, not through 0°."""
    Rz = pin.rpy.rpyToMatrix
    rs = RotationSpline.between(Rz(0, 0, np.radians(170)), Rz(0, 0, np.radians(-170)), 1.0)
    R_mid = rs.sample(0.5)[0]
    yaw = np.degrees(np.arctan2(R_mid[1, 0], R_mid[0, 0]))
    assert abs(abs(yaw) - 180.0) < 1e-6


def test_pose_spline_keeps_the_start_velocity_for_smooth_replanning():
    """A re-planned pose spline starts with the velocity of the sample it starts from."""
    start = PoseSample(np.zeros(3), np.eye(3), np.array([0.3, -0.1, 0.2]), np.zeros(3))
    ps = PoseSpline.between(start, [0.2, 0.1, 0.05], np.eye(3), 0.4, start_time=1.0)
    np.testing.assert_allclose(ps.sample(1.0).linear_velocity, [0.3, -0.1, 0.2])
    np.testing.assert_allclose(ps.sample(1.4).position, [0.2, 0.1, 0.05], atol=1e-12)
    q = ps.sample(1.4).quaternion_xyzw
    np.testing.assert_allclose(q, [0, 0, 0, 1], atol=1e-12)

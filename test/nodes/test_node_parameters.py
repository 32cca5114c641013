"""Run-time parameter changes, in process with real rclpy nodes: refused with a reason when
they could not take effect (estimator_node: all read at start-up; gait_node: the few the
state machine reads only at start-up) or are not finite (gait_node), never reported
successful and ignored."""

from __future__ import annotations

import math
from typing import Any

import pytest

rclpy = pytest.importorskip("rclpy")


@pytest.fixture
def ros() -> Any:
    rclpy.init()  # the domain test/conftest.py holds for this run
    yield
    rclpy.try_shutdown()


def test_estimator_parameters_are_read_only(ros: Any) -> None:
    from rclpy.parameter import Parameter

    from balance_estimators.nodes.estimator_node import PARAMS, make_node

    node = make_node()
    try:
        assert all(spec.read_only for spec in PARAMS), [s.name for s in PARAMS if not s.read_only]
        for name, value in (("gravity", 5.0), ("input.max_skew", 5.0), ("ground.height", 0.1)):
            (result,) = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful, name
            assert "read-only" in result.reason.lower(), result.reason
        assert node.get_parameter("gravity").value == pytest.approx(9.81)
    finally:
        node.destroy_node()


def test_gait_parameters_must_be_finite_at_run_time(ros: Any) -> None:
    from rclpy.parameter import Parameter

    from balance_estimators.nodes.gait_node import make_node

    node = make_node()
    try:
        before = node.gait.transitions.step_margin
        (result,) = node.set_parameters([Parameter("step_margin", value=math.nan)])
        assert not result.successful
        assert "step_margin must be finite" in result.reason
        assert node.gait.transitions.step_margin == before
        (result,) = node.set_parameters([Parameter("max_step_length", value=0.3)])
        assert result.successful and node.gait.max_step_length == 0.3
    finally:
        node.destroy_node()


def test_gait_parameters_read_only_at_start_up_are_refused_at_run_time(ros: Any) -> None:
    """push_observer_time_constant, ground_height (the push observer is built once) and
    com_height (read at reset): a change is refused as read-only, not accepted and ignored;
    the other gait parameters still change live."""
    from rclpy.parameter import Parameter

    from balance_estimators.nodes.gait_node import make_node

    node = make_node()
    try:
        params = node.machine.params
        for name, value in (
            ("push_observer_time_constant", 0.5),
            ("ground_height", 0.05),
            ("com_height", 0.5),
        ):
            before = node.get_parameter(name).value
            assert node.describe_parameter(name).read_only, name
            (result,) = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful, name
            assert "read-only" in result.reason.lower(), result.reason
            assert node.get_parameter(name).value == before
        assert node.machine.params == params
        (result,) = node.set_parameters([Parameter("lean_gain", value=4.0)])
        assert result.successful and node.machine.params.lean_gain == 4.0
    finally:
        node.destroy_node()

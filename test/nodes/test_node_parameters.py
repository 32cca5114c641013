"""Run-time parameter changes, in process with real rclpy nodes: refused with a reason when
they could not take effect (estimator_node: all read at start-up) or are not finite
(gait_node), never reported successful and ignored."""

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
        before = node.gait.transitions.ground_height
        (result,) = node.set_parameters([Parameter("ground_height", value=math.nan)])
        assert not result.successful
        assert "ground_height must be finite" in result.reason
        assert node.gait.transitions.ground_height == before
        (result,) = node.set_parameters([Parameter("max_step_length", value=0.3)])
        assert result.successful and node.gait.max_step_length == 0.3
    finally:
        node.destroy_node()

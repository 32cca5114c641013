"""DiagnosticsCounter, in process with a real rclpy context: /diagnostics on wall time also
under use_sim_time with no /clock, and warnings throttled per reason."""

from __future__ import annotations

import time
from typing import Any

import pytest

from balance_estimators.nodes.common import DiagnosticsCounter

rclpy = pytest.importorskip("rclpy")


@pytest.fixture
def context() -> Any:
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)  # the domain test/conftest.py holds for this run
    yield ctx
    ctx.try_shutdown()


def test_diagnostics_go_out_on_wall_time_while_sim_time_stands_still(context: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    node = Node(
        "diag_probe",
        context=context,
        parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)],
    )
    got: list[Any] = []
    node.create_subscription(DiagnosticArray, "/diagnostics", got.append, 10)
    diag = DiagnosticsCounter(node, "probe", period=0.2)
    diag.count("bad_input")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    end = time.monotonic() + 2.0
    while time.monotonic() < end and len(got) < 3:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    node.destroy_node()
    assert len(got) >= 3, "no /clock: sim time stands still, the counters must still go out"
    values = {kv.key: kv.value for kv in got[-1].status[0].values}
    assert values["bad_input"] == "1"


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str) -> None:
        self.lines.append(text)


def test_warnings_are_throttled_per_reason_not_per_call_site(context: Any) -> None:
    from rclpy.node import Node

    node = Node("diag_probe_log", context=context)
    logger = _Logger()
    node.get_logger = lambda: logger  # type: ignore[method-assign]
    diag = DiagnosticsCounter(node, "probe")
    for reason in ("a", "b", "c", "a", "b", "c"):
        diag.count(reason, f"reason {reason}")
    node.destroy_node()
    assert logger.lines == [
        "reason a (seen 1 times)",
        "reason b (seen 1 times)",
        "reason c (seen 1 times)",
    ]
    assert diag.counts == {"a": 2, "b": 2, "c": 2}

"""run_node's shutdown paths, in process with a real rclpy context and node.

A Ctrl-C whose KeyboardInterrupt lands in a finalizer (``Future.__del__`` during a spin) is
swallowed by Python and only printed; rclpy's signal handler has already shut the context
down, so the spin goes on and fails on it. Seen once in a fresh-clone CI under load
(sim_bridge: "failed to initialize wait set: the given context is not valid", exit 1). The
fake executors below replay that sequence deterministically.
"""

from __future__ import annotations

import gc
import subprocess
import sys
from pathlib import Path

import pytest

from balance_estimators.nodes.common import run_node

rclpy = pytest.importorskip("rclpy")


class _InterruptedInFinalizer:
    """An object whose finalizer raises KeyboardInterrupt, as a SIGINT landing there does."""

    def __del__(self) -> None:
        raise KeyboardInterrupt


class _Spinner:
    """A stand-in executor: ``spin`` runs `body` (the part of a spin under test)."""

    def __init__(self, body) -> None:  # type: ignore[no-untyped-def]
        self.body = body
        self.nodes: list[object] = []
        self.shut_down = False

    def add_node(self, node: object) -> None:
        self.nodes.append(node)

    def spin(self) -> None:
        self.body()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self.shut_down = True
        return True


def _node():  # type: ignore[no-untyped-def]
    from rclpy.node import Node

    return Node("run_node_probe")


def test_ctrl_c_swallowed_in_a_finalizer_then_a_failing_spin_exits_0_quietly(capfd) -> None:
    """The KeyboardInterrupt raised in a __del__ is not printed, and the spin's error on the
    context the signal shut down ends the node with 0 and no traceback."""

    def body() -> None:
        _InterruptedInFinalizer()  # dropped at once: its __del__ raises
        gc.collect()
        rclpy.shutdown()  # what rclpy's SIGINT handler does
        raise RuntimeError("failed to initialize wait set: the given context is not valid")

    spinner = _Spinner(body)
    assert run_node("probe", _node, args=[], executor=lambda: spinner) == 0
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert spinner.shut_down and not rclpy.ok()


def test_a_spin_error_while_the_context_is_up_is_raised() -> None:
    """Not a shutdown: the error propagates (and the context is still shut down after)."""

    def body() -> None:
        raise RuntimeError("a real failure")

    with pytest.raises(RuntimeError, match="a real failure"):
        run_node("probe", _node, args=[], executor=lambda: _Spinner(body))
    assert not rclpy.ok()


def test_a_project_error_while_spinning_is_a_bug_not_a_configuration_error(capfd) -> None:
    """A BalanceError other than a ConfigError (here a StateError) escaping a callback once
    the node runs is raised with its traceback, not printed as "configuration error" with
    exit 2 as one raised while the node is built (or a ConfigError while it runs) is."""
    from balance_estimators.errors import ConfigError, StateError

    def body() -> None:
        raise StateError("index 7 out of range")

    with pytest.raises(StateError, match="index 7"):
        run_node("probe", _node, args=[], executor=lambda: _Spinner(body))
    assert "configuration error" not in capfd.readouterr().err

    def broken() -> None:
        raise ConfigError('robot_model "x.xml" not found')

    assert run_node("probe", broken, args=[], executor=lambda: _Spinner(lambda: None)) == 2
    assert capfd.readouterr().err.strip() == (
        'probe: configuration error: robot_model "x.xml" not found'
    )

    def late() -> None:  # a configuration found wrong once running (an unwritable bag dir)
        raise ConfigError("cannot record into '/x': not a directory")

    assert run_node("probe", _node, args=[], executor=lambda: _Spinner(late)) == 2
    assert "probe: configuration error: cannot record into" in capfd.readouterr().err


def test_other_unraisable_exceptions_still_reach_the_previous_hook(monkeypatch) -> None:
    """Only KeyboardInterrupt is kept quiet during the spin: a finalizer's other error goes to
    the hook that was installed before (here a recorder), which is back in place after."""
    import sys

    seen: list[BaseException | None] = []

    def recorder(unraisable) -> None:  # type: ignore[no-untyped-def]
        seen.append(unraisable.exc_value)

    monkeypatch.setattr(sys, "unraisablehook", recorder)

    class _Broken:
        def __del__(self) -> None:
            raise ValueError("finalizer bug")

    def body() -> None:
        _InterruptedInFinalizer()
        _Broken()
        gc.collect()
        rclpy.shutdown()

    assert run_node("probe", _node, args=[], executor=lambda: _Spinner(body)) == 0
    assert [type(e) for e in seen] == [ValueError]
    assert sys.unraisablehook is recorder


NODES = Path(__file__).resolve().parents[2] / "balance_estimators" / "nodes"
BAD_START_UP = [
    # (node, bad parameter, what the one line must say)
    ("gait_node", "lean_gain:=5", 'parameter "lean_gain" must be a double'),
    ("gait_node", "median_window:=2.5", 'parameter "median_window" must be an integer'),
    ("gait_node", "input.max_skew:=20.0", 'parameter "input.max_skew" must be within [0, 10]'),
    ("gait_node", "robot_model:=/nonexistent.xml", "/nonexistent.xml"),
    ("gait_node", "feet.left:=nope", '"nope"'),
    ("gait_node", "root_body:=nope", 'root body "nope"'),
    ("gait_node", "reference:=zmp", "expected one of: 'sfpe'"),
    ("tracking_node", "support_error:=bogus", "expected one of: 'single_support'"),
    ("tracking_node", "controller:=bogus", "expected one of: 'ik', 'qp'"),
]


@pytest.mark.parametrize(("node", "param", "said"), BAD_START_UP)
def test_a_bad_start_up_parameter_is_one_line_and_exit_2(node: str, param: str, said: str) -> None:
    """The node process ends at once with exit code 2 and one line naming the parameter and
    what was expected: no traceback (rclpy's parameter exceptions, ModelError, a value not in
    the parameter's choices)."""
    res = subprocess.run(
        [sys.executable, str(NODES / f"{node}.py"), "--ros-args", "-p", param],
        capture_output=True,
        text=True,
        timeout=120,
    )
    out = res.stdout + res.stderr
    assert res.returncode == 2, out
    assert "Traceback" not in out, out
    lines = [line for line in out.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{node}: configuration error: "), out
    assert said in lines[0], out

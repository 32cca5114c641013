"""The closed loop over real DDS: sim_bridge + estimator_node + gait_node + tracking_node as
four processes in lockstep (scripts/ros_closed_loop.py) keep the biped up through pushes,
exactly as the in-process lockstep runner does."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.dds, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "ros_closed_loop.py"


def _entries(states: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """State entries after the initial Stand, times to the ns."""
    return [(name, round(t, 9)) for name, t in states[1:]]


def _in_process_entries(result: RunResult) -> list[tuple[str, float]]:
    """Every state entry of an in-process run (the initial Stand included), times to the ns."""
    return [
        (name, round(float(t), 9))
        for i, (name, t) in enumerate(zip(result.states, result.time, strict=True))
        if i == 0 or result.states[i - 1] != name
    ]


def _run_loop(*args: str) -> tuple[dict[str, Any], int]:
    """Run the four-process loop with `args`; its JSON summary and exit code, after checking
    that a summary came and every node exited 0."""
    res = subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=240, cwd=ROOT
    )
    lines = [x for x in res.stdout.splitlines() if x.startswith("{")]
    assert lines, f"no summary (rc={res.returncode}):\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    s: dict[str, Any] = json.loads(lines[-1])
    assert s["exit_codes"] == dict.fromkeys(
        ("estimator_node", "gait_node", "tracking_node", "sim_bridge"), 0
    )
    return s, res.returncode


def _recovery_step(entries: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """The entries from the first Push up to and including the Stand that follows it."""
    names = [n for n, _ in entries]
    i = names.index("Push")
    j = names.index("Stand", i)
    return entries[i : j + 1]


def test_lean_then_recovery_step_over_ros() -> None:
    """4 N·s from behind at 1 s is absorbed by leaning (no step); 11 N·s at 2.5 s gives a
    recovery step whose states are entered at exactly the ticks the in-process runner enters
    them; both runs are up at 4.5 s; every node exits 0.

    (How many steps a push takes is the gait's business — test_runner.py — and flips with
    gait changes near a threshold; what this test pins is that DDS changes nothing. The
    comparison is tick by tick over the recovery step: later, the 1e-16 rounding of the DDS
    path (quaternions, the base twist through the base frame), grown through the IK's
    integrated reference, can move a threshold crossing by a tick — measured at 11 N·s: the
    first 9 transitions identical, the 10th one tick apart.)"""
    from balance_estimators.gait.runner import Push, run, scenario

    ref = run(
        scenario(pushes=[Push(1.0, (40.0, 0.0, 0.0)), Push(2.5, (110.0, 0.0, 0.0))], duration=4.5)
    )
    ref_entries = _in_process_entries(ref)[1:]
    pushes = ["--push", "1.0", "40", "0", "--push", "2.5", "110", "0"]
    s, returncode = _run_loop("--duration", "4.5", *pushes)
    assert not s["tracebacks"]
    assert s["stalls"] == 0, "lockstep: once started, every state was answered"
    assert s["sim_time"] >= 4.5 and s["commands"] >= 890  # one command per 5 ms tick
    assert [(p["time"], p["force"]) for p in s["published_pushes"]] == [
        (1.0, [40.0, 0.0, 0.0]),
        (2.5, [110.0, 0.0, 0.0]),
    ]
    before = [state for state, t in s["states"] if t < 2.5]
    assert before == ["Stand"], f"the 4 N·s push should be leaned out: {s['states']}"
    after = [state for state, t in s["states"] if t >= 2.5]
    assert after[:5] == ["Push", "Lift", "Swing", "Drop", "Settle"], s["states"]
    # The recovery step: the same transitions at the same ticks.
    got_entries = _recovery_step(_entries(s["states"]))
    assert got_entries == _recovery_step(ref_entries), (s["states"], ref_entries)
    assert s["steps_taken"] >= 1 and ref.steps_taken >= 1
    assert s["survived"] and ref.survived
    assert returncode == 0


def test_walking_sideways_then_turning_on_the_spot_over_ros() -> None:
    """/cmd_vel from the driver: 0.1 m/s along linear y (published before the first tick),
    then at 3 s a yaw rate of 0.3 rad/s alone. Over DDS the biped walks to its left — the
    first two steps enter their states at exactly the ticks of the in-process run with the
    same commands (measured: all 43 entries of a 4 s sideways walk; within one tick when the
    driver had to start the loop with a step) — stops and turns on the
    spot (in-process: 2 turn steps by 7 s); it stays up, its pelvis travels what the
    in-process COM travels (0.28 m to the left; ±20 %: the second command arrives at the
    tick it arrives, not on the step grid), within 5 cm along x; the gait node counts turn
    steps, reports a turned heading and no clipping."""
    from balance_estimators.gait.runner import run, scenario

    ref = run(scenario(duration=7.0, cmd_vel=((0.0, 0.0, 0.1), (3.0, 0.0, 0.0, 0.3))))
    ref_entries = _in_process_entries(ref)
    commands = ["--cmd-vel", "0", "0", "0.1", "0", "--cmd-vel", "3", "0", "0", "0.3"]
    s, returncode = _run_loop("--duration", "7", *commands)
    assert s["survived"] and ref.survived and returncode == 0
    got = [(name, round(t, 9)) for name, t in s["states"]]
    if s["kicks"] <= 3:  # the loop started on the state at t = 0, as in-process
        assert got[:13] == ref_entries[:13], (got[:13], ref_entries[:13])
    else:
        # No command came back for three republishes of the first state (a node's own
        # discovery still incomplete; the estimator drops a repeated stamp), so the driver
        # stepped: the loop started one 5 ms tick late (seen once in a fresh-clone CI,
        # 2026-12-25). The same states in order, each within that tick.
        assert [n for n, _ in got[:13]] == [n for n, _ in ref_entries[:13]], got[:13]
        assert all(
            0.0 <= a - b <= 0.005 + 1e-9
            for (_, a), (_, b) in zip(got[:13], ref_entries[:13], strict=True)
        ), got[:13]
    travel = ref.com[-1, :2] - ref.com[0, :2]
    assert 0.8 * travel[1] < s["pelvis_travel"][1] < 1.2 * travel[1] and travel[1] > 0.2
    assert abs(s["pelvis_travel"][0]) < 0.05
    gait = s["diagnostics"]["gait_node: estimates and targets"]
    assert "lateral_cmd_vel_clipped" not in gait, gait
    assert int(gait["steps_taken"]) == s["steps_taken"] >= 6
    assert int(gait["turn_steps"]) >= 1 and ref.turn_steps >= 1
    assert float(gait["heading_rad"]) > 0.2


_DRIVER = f"""
import os, signal, sys
sys.path.insert(0, {str(SCRIPT.parent)!r})
import rclpy.node
import ros_closed_loop as r
procs = []
_init = r.NodeProcess.__init__
def _record(self, *a, **k):
    _init(self, *a, **k)
    procs.append(self)
r.NodeProcess.__init__ = _record
def on_command(n, act):
    # wrap the driver's /joint_commands callback: act(sim_bridge) at the n-th command
    create = rclpy.node.Node.create_subscription
    def create_subscription(self, msg_type, topic, callback, *a, **k):
        if topic == "/joint_commands":
            seen = [0]
            def counted(msg, callback=callback):
                seen[0] += 1
                if seen[0] == n:
                    act(next(p for p in procs if p.name == "sim_bridge"))
                callback(msg)
            return create(self, msg_type, topic, counted, *a, **k)
        return create(self, msg_type, topic, callback, *a, **k)
    rclpy.node.Node.create_subscription = create_subscription
"""


def _run_driver(code: str, *args: str, timeout: float = 240) -> tuple[dict[str, Any], int, str]:
    """Run main(args) of the driver in a subprocess after `code` (on top of _DRIVER); its
    JSON summary, exit code and stderr."""
    proc = subprocess.Popen(
        [sys.executable, "-c", f"{_DRIVER}\n{code}\nsys.exit(r.main({list(args)!r}))"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        start_new_session=True,  # a driver that hangs is killed with its nodes
    )
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        pytest.fail(f"the driver did not end in {timeout:g} s:\n{stdout[-3000:]}\n{stderr[-3000:]}")
    lines = [x for x in stdout.splitlines() if x.startswith("{")]
    assert lines, f"no summary (rc={proc.returncode}):\n{stdout[-3000:]}\n{stderr[-3000:]}"
    return json.loads(lines[-1]), proc.returncode, stderr


def test_a_node_dead_at_start_up_is_reported_with_its_output() -> None:
    """A node that cannot start (its module does not exist): the driver still prints its
    summary — the error, every node's exit code and the dead node's last output lines —
    and exits 1 (it used to raise and print nothing)."""
    s, returncode, stderr = _run_driver(
        'r.NODES["gait_node"] = ("balance_estimators.nodes.no_such_gait_node", [])',
        "--duration",
        "0.1",
    )
    assert returncode == 1
    assert "gait_node" in s["error"] and "gait_node" in stderr
    assert s["exit_codes"]["gait_node"] == 1
    assert any("No module named" in line for line in s["node_output"]["gait_node"])
    assert "Traceback" not in stderr


def test_a_node_dying_mid_run_ends_the_run_with_a_report() -> None:
    """The sim bridge is killed at the driver's 100th /joint_commands (0.5 s of a 30 s run,
    through a wrapped subscription callback): the driver notices the dead process, stops the
    others and exits 1 with a summary naming sim_bridge and what was reached (it used to
    re-kick the dead sim forever)."""
    s, returncode, _ = _run_driver(
        "on_command(100, lambda sim: sim.proc.kill())",
        "--duration",
        "30",
        "--stall-timeout",
        "2",
    )
    assert returncode == 1
    assert "sim_bridge exited with code -9" in s["error"], s["error"]
    assert s["exit_codes"]["sim_bridge"] == -9
    assert s["commands"] >= 100 and 0.45 < s["sim_time"] < 29
    assert set(s["node_output"]) == {"estimator_node", "gait_node", "tracking_node", "sim_bridge"}


def test_a_stalled_loop_gives_up_after_max_stalls() -> None:
    """The sim bridge is stopped (SIGSTOP, alive but silent) at the 100th command: after
    --max-stalls 1 re-kick (answered by nobody: the kick waits its 30 s) the run fails with
    an error saying so and exits 1 (it used to re-kick forever). The sim is continued
    (SIGCONT) before the driver stops it."""
    s, returncode, _ = _run_driver(
        "on_command(100, lambda sim: os.kill(sim.proc.pid, signal.SIGSTOP))\n"
        "_stop = r.NodeProcess.stop\n"
        "def stop(self):\n"
        "    if self.proc.poll() is None:\n"
        "        os.kill(self.proc.pid, signal.SIGCONT)\n"
        "    return _stop(self)\n"
        "r.NodeProcess.stop = stop",
        "--duration",
        "30",
        "--stall-timeout",
        "1",
        "--max-stalls",
        "1",
    )
    assert returncode == 1
    assert "stalled" in s["error"], s["error"]
    assert s["stalls"] == 1 and s["commands"] >= 100

"""The closed loop over real DDS: sim_bridge + estimator_node + gait_node + tracking_node as
four processes in lockstep (scripts/ros_closed_loop.py) keep the biped up through pushes,
exactly as the in-process lockstep runner does."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.dds, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "ros_closed_loop.py"
TICK = 0.005  # s, control period of the lockstep loop (config/tracking.yaml dt)


def _entries(states: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """State entries after the initial Stand, times to the ns."""
    return [(name, round(t, 9)) for name, t in states[1:]]


def test_lean_then_recovery_step_over_ros() -> None:
    """4 N·s from behind at 1 s is absorbed by leaning (no step); 10 N·s at 2.5 s gives a
    recovery step; every state is entered within a tick of the in-process runner's entry, the
    step count and the outcome are the runner's, the robot is up at 4.5 s, every node exits 0.

    (How many steps a push takes is the gait's business — test_runner.py — and flips with
    gait changes near a threshold; what this test pins is that DDS changes nothing.)"""
    from balance_estimators.gait.runner import Push, run, scenario

    ref = run(
        scenario(pushes=[Push(1.0, (40.0, 0.0, 0.0)), Push(2.5, (100.0, 0.0, 0.0))], duration=4.5)
    )
    ref_states = [(s, float(t)) for s, t in zip(ref.states, ref.time, strict=True)]
    ref_entries = _entries(
        [x for i, x in enumerate(ref_states) if i == 0 or ref_states[i - 1][0] != x[0]]
    )
    pushes = ["--push", "1.0", "40", "0", "--push", "2.5", "100", "0"]
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--duration", "4.5", *pushes],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    lines = [x for x in res.stdout.splitlines() if x.startswith("{")]
    assert lines, f"no summary (rc={res.returncode}):\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    s = json.loads(lines[-1])
    assert s["exit_codes"] == dict.fromkeys(
        ("estimator_node", "gait_node", "tracking_node", "sim_bridge"), 0
    )
    assert not s["tracebacks"]
    assert s["stalls"] == 0, "lockstep: once started, every state was answered"
    assert s["sim_time"] >= 4.5 and s["commands"] >= 890  # one command per 5 ms tick
    assert [(p["time"], p["force"]) for p in s["published_pushes"]] == [
        (1.0, [40.0, 0.0, 0.0]),
        (2.5, [100.0, 0.0, 0.0]),
    ]
    before = [state for state, t in s["states"] if t < 2.5]
    assert before == ["Stand"], f"the 4 N·s push should be leaned out: {s['states']}"
    after = [state for state, t in s["states"] if t >= 2.5]
    assert after[:5] == ["Push", "Lift", "Swing", "Drop", "Settle"], s["states"]
    # The same transitions, each within one control tick of the runner's: the DDS path
    # rounds the base twist through the base frame (1e-16), and a step's contact events
    # amplify such differences until a threshold crossing moves by a tick (seen once: Stand
    # entered at 2.985 s over ROS, 2.990 s in-process).
    got_entries = _entries(s["states"])
    assert [n for n, _ in got_entries] == [n for n, _ in ref_entries], (got_entries, ref_entries)
    for (name, t), (_, t_ref) in zip(got_entries, ref_entries, strict=True):
        assert abs(t - t_ref) <= TICK + 1e-9, (name, t, t_ref)
    assert s["steps_taken"] == ref.steps_taken >= 1
    assert s["survived"] and ref.survived
    assert s["final_state"] == ref.final_state
    assert res.returncode == 0

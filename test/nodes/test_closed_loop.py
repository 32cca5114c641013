"""The closed loop over real DDS: sim_bridge + estimator_node + gait_node + tracking_node as
four processes in lockstep (scripts/ros_closed_loop.py) keep the biped up through pushes."""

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


def test_lean_then_one_recovery_step_over_ros() -> None:
    """4 N·s from behind at 1 s is absorbed by leaning (no step); 12 N·s at 2.5 s gives
    exactly one recovery step; the robot ends standing at 4.5 s, every node exits 0."""
    pushes = ["--push", "1.0", "40", "0", "--push", "2.5", "120", "0"]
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
    assert s["stalls"] == 0, "lockstep: every command arrived, the driver never re-kicked"
    assert s["sim_time"] >= 4.5 and s["commands"] >= 899  # one command per 5 ms tick
    assert all(p["accepted"] for p in s["pushes"]) and len(s["pushes"]) == 2
    before = [state for state, t in s["states"] if t < 2.5]
    assert before == ["Stand"], f"the 4 N·s push should be leaned out: {s['states']}"
    after = [state for state, t in s["states"] if t >= 2.5]
    assert after == ["Push", "Lift", "Swing", "Drop", "Settle", "Stand"], s["states"]
    assert s["steps_taken"] == 1
    assert s["survived"] and s["final_state"] == "Stand"
    assert res.returncode == 0

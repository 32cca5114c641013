"""Recording a running simulation: the callback recorder and the proxy for the gait runner."""

from __future__ import annotations

from pathlib import Path

import pytest

from balance_estimators.bags.reader import BagReader
from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.simrecord import RecordingSimulation, SimBagRecorder
from balance_estimators.gait import runner
from balance_estimators.robot import load_robot
from balance_estimators.suite import BalanceEstimator
from sim_bridge.sim import Simulation


def test_callback_recorder_rates_and_pushes(tmp_path: Path) -> None:
    """sim.run(callback=SimBagRecorder, every=2) for 0.2 s: 100 states at 500 Hz, estimates
    every 5th state, markers every 4th estimate, the push as a start/end pair."""
    sim = Simulation("biped")
    sim.apply_push("torso", [30.0, 0.0, 0.0], duration=0.05, start_time=0.05)
    est = BalanceEstimator(load_robot(sim.path))
    with SimBagRecorder(tmp_path / "cb", sim, est, estimate_every=5, markers_every=4) as rec:
        sim.run(0.2, callback=rec, every=2)
    reader = BagReader(tmp_path / "cb")
    counts: dict[str, int] = {}
    for m in reader.messages(raw=True):
        counts[m.topic] = counts.get(m.topic, 0) + 1
        assert m.msgtype == TOPIC_TYPES[m.topic]
    assert counts["/joint_states"] == counts["/base_odom"] == counts["/clock"] == 100
    assert counts["/balance/estimate"] == 20 and counts["/balance/markers"] == 5
    assert counts["/sim/push"] == 2
    assert reader.custom_data["robot_model"] == "biped"


def test_gait_runner_is_recorded_through_the_proxy(tmp_path: Path) -> None:
    """runner.run(..., RecordingSimulation(...)) records the closed loop; /gait/targets from
    the RunResult are merged in stamp order with the state topics."""
    sim = Simulation("biped", keyframe="standing")
    with SimBagRecorder(tmp_path / "gait", sim, ordered=True) as rec:
        result = runner.run(runner.scenario(duration=0.3), RecordingSimulation(sim, rec, 2))
        rec.record_run_targets(result)
    messages = list(BagReader(tmp_path / "gait").messages())
    stamps = [m.stamp_ns for m in messages]
    assert stamps == sorted(stamps)
    targets = [m for m in messages if m.topic == "/gait/targets"]
    assert len(targets) == len(result.time) and targets[0].msg.state == result.states[0]
    assert sum(m.topic == "/joint_states" for m in messages) == 150


def test_with_block_finishes_the_bag_when_the_run_fails(tmp_path: Path) -> None:
    """``with Simulation(...) as sim, SimBagRecorder(...) as rec`` yields both objects; an
    error mid-run propagates, and the bag is still finished: metadata.yaml written, the 5
    states recorded before the error (10 ms at every 2nd 1-ms step) readable."""
    path = tmp_path / "crash"
    with (
        pytest.raises(RuntimeError, match="controller crashed"),
        Simulation("biped") as sim,
        SimBagRecorder(path, sim) as rec,
    ):
        assert isinstance(sim, Simulation) and isinstance(rec, SimBagRecorder)
        sim.run(0.01, callback=rec, every=2)
        raise RuntimeError("controller crashed")
    assert (path / "metadata.yaml").is_file()
    assert len(list(BagReader(path).messages(["/joint_states"], raw=True))) == 5

"""Parameters, servo gain groups and push scripts: parsing and validation."""

from __future__ import annotations

from pathlib import Path

import pytest

from balance_estimators.errors import ConfigError, ModelError, SimError
from sim_bridge.config import DEFAULT_CONFIG, load_config
from sim_bridge.pushes import parse_push_script
from sim_bridge.servo import ServoGains, gains_for_joints
from sim_bridge.sim import Simulation


def test_default_parameter_file_loads() -> None:
    """config/sim_bridge.yaml is in ROS 2 parameter layout and has gains for both models."""
    cfg = load_config(DEFAULT_CONFIG)
    assert cfg.timestep == 0.001 and cfg.model == "biped" and cfg.pacing == "realtime"
    for name in ("biped", "humanoid"):
        assert cfg.gains_for(name)


def test_bad_parameter_files_are_rejected(tmp_path: Path) -> None:
    """Wrong layout, out-of-range values and malformed gains raise ConfigError naming them."""
    cases = {
        "params: {}": "ros__parameters",
        "sim_bridge:\n  ros__parameters:\n    timestep: 0.5": "timestep",
        "sim_bridge:\n  ros__parameters:\n    pacing: warp": "pacing",
        "sim_bridge:\n  ros__parameters:\n    servo: {biped: {hip: {kp: 1}}}": "kp",
    }
    for text, needle in cases.items():
        p = tmp_path / "bad.yaml"
        p.write_text(text)
        with pytest.raises(ConfigError, match=needle):
            load_config(p)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")


def test_gain_groups_longest_match_wins() -> None:
    """A joint takes the gains of the longest group name it contains; no match is an error."""
    groups = {"ankle": ServoGains(300.0, 5.0), "ankle_yaw": ServoGains(100.0, 2.0)}
    kp, kd = gains_for_joints(["left_ankle_pitch", "left_ankle_yaw"], groups)
    assert kp.tolist() == [300.0, 100.0] and kd.tolist() == [5.0, 2.0]
    with pytest.raises(ConfigError, match="matches no servo gain group"):
        gains_for_joints(["left_knee"], groups)
    with pytest.raises(ConfigError, match=">= 0"):
        gains_for_joints(["left_ankle_yaw"], {"ankle": ServoGains(-1.0, 0.0)})


def test_simulation_uses_configured_gains() -> None:
    """The servos get exactly the per-group gains of the parameter file."""
    sim = Simulation("biped")
    kp, kd = sim.gains
    groups = load_config().gains_for("biped")
    i = sim.joint_names.index("left_knee")
    j = sim.joint_names.index("right_ankle_yaw")
    assert (kp[i], kd[i]) == (groups["knee"].kp, groups["knee"].kd)
    assert (kp[j], kd[j]) == (groups["ankle_yaw"].kp, groups["ankle_yaw"].kd)


def test_push_script_entries_are_validated() -> None:
    """Script entries need time, body, force and duration; bad fields name the entry index."""
    ok = parse_push_script([{"time": 1, "body": "torso", "force": [1, 2, 3], "duration": 0.1}])
    assert ok[0].point == (0.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="entry 0"):
        parse_push_script([{"time": 1, "body": "torso", "force": [1, 2, 3]}])
    with pytest.raises(ConfigError, match="entry 1"):
        parse_push_script(
            [ok[0].__dict__, {"time": -1, "body": "x", "force": [0, 0, 0], "duration": 1}]
        )


def test_bad_model_and_keyframe_and_timestep() -> None:
    """Unknown models, keyframes and out-of-range timesteps raise clear errors."""
    with pytest.raises(ModelError, match="neither a bundled model"):
        Simulation("quadruped")
    with pytest.raises(SimError, match="keyframes"):
        Simulation("biped", keyframe="handstand")
    with pytest.raises(SimError, match="timestep"):
        Simulation("biped", timestep=0.1)


def test_viewer_without_display_stays_headless(monkeypatch: pytest.MonkeyPatch) -> None:
    """Asking for the viewer without a display warns and keeps simulating headless."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.warns(UserWarning, match="headless"):
        sim = Simulation("biped", viewer=True)
    sim.step(5)
    assert sim.step_count == 5

"""Converters from the simulation, suite and gait result objects to bag messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from balance_estimators.bags.analyze import states_from_recording
from balance_estimators.bags.convert import (
    balance_estimate_msg,
    balance_markers_msg,
    foot_contacts_msg,
    gait_targets_msg,
    odometry_msg,
    push_messages,
)
from balance_estimators.bags.events import pushes_from_samples
from balance_estimators.bags.messages import build_message, message_to_dict
from balance_estimators.bags.recording import PushSamples, load_recording
from balance_estimators.bags.simrecord import SimBagRecorder
from balance_estimators.gait.feet import Foot
from balance_estimators.gait.spline import PoseSample
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.robot import load_robot, mujoco_to_pinocchio
from balance_estimators.suite import BalanceEstimator
from sim_bridge.sim import Simulation


@pytest.fixture(scope="module")
def pushed_sim() -> Simulation:
    """The biped 50 ms into a diagonal 40 N push (both feet loaded, COP off-centre)."""
    sim = Simulation("biped")
    sim.step(200)
    sim.apply_push("torso", [30.0, 10.0, 0.0], duration=0.1)
    sim.step(50)
    return sim


def test_foot_wrench_is_about_the_cop(pushed_sim: Simulation) -> None:
    """FootContact.wrench is taken about the COP: τ_P = τ_r + (r − P) × F, and for a flat
    foot on flat ground its horizontal components vanish (the defining COP property)."""
    contacts = pushed_sim.contacts()
    msg = foot_contacts_msg(contacts, 0)
    for k, foot in enumerate(msg["feet"]):
        assert foot["name"] == contacts.names[k] and foot["in_contact"]
        tau = np.array([foot["wrench"]["torque"][a] for a in "xyz"])
        force = contacts.forces[k]
        expected = contacts.torques[k] + np.cross(contacts.references[k] - contacts.cops[k], force)
        np.testing.assert_allclose(tau, expected, atol=1e-12)
        assert np.hypot(tau[0], tau[1]) < 1e-3 * np.linalg.norm(force) * 0.1
        assert np.hypot(*contacts.torques[k][:2]) > 10 * np.hypot(tau[0], tau[1])


def test_odometry_twist_is_in_the_body_frame(pushed_sim: Simulation) -> None:
    """Odometry twist = Pinocchio's free-flyer velocity (both in the root frame)."""
    base = pushed_sim.base_state()
    msg = odometry_msg(base, 0)
    robot = load_robot(pushed_sim.path)
    state = mujoco_to_pinocchio(robot, pushed_sim.data.qpos, pushed_sim.data.qvel)
    lin = [msg["twist"]["twist"]["linear"][a] for a in "xyz"]
    ang = [msg["twist"]["twist"]["angular"][a] for a in "xyz"]
    np.testing.assert_allclose(lin, state.v[0:3], atol=1e-12)
    np.testing.assert_allclose(ang, state.v[3:6], atol=1e-12)
    quat = [msg["pose"]["pose"]["orientation"][a] for a in "xyzw"]
    np.testing.assert_allclose(quat, state.q[3:7], atol=1e-12)


def test_recorded_states_equal_the_simulated_ones(tmp_path: Path) -> None:
    """Sim → bag → Recording → Pinocchio (Q, V) equals mujoco_to_pinocchio at each step."""
    sim = Simulation("biped")
    robot = load_robot(sim.path)
    expected: list[tuple[np.ndarray, np.ndarray]] = []
    sim.apply_push("torso", [20.0, -15.0, 0.0], duration=0.05, start_time=0.01)

    with SimBagRecorder(tmp_path / "states", sim) as recorder:

        def callback(s: Simulation) -> None:
            recorder(s)
            st = mujoco_to_pinocchio(robot, s.data.qpos, s.data.qvel)
            expected.append((st.q, st.v))

        sim.run(0.1, callback=callback, every=5)
    rec = load_recording(tmp_path / "states")
    Q, V = states_from_recording(robot, rec)
    assert len(rec) == len(expected) == 20
    np.testing.assert_allclose(Q, [q for q, _ in expected], atol=1e-12)
    np.testing.assert_allclose(V, [v for _, v in expected], atol=1e-12)


def test_push_messages_carry_the_exact_impulse(pushed_sim: Simulation) -> None:
    """A push's two WrenchStamped samples give back F·duration and its time span."""
    (push,) = pushed_sim.pushes
    samples = push_messages(push)
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    forces = np.array([[m["wrench"]["force"][a] for a in "xyz"] for _, m in samples])
    (event,) = pushes_from_samples(PushSamples(stamps, forces, np.zeros_like(forces)))
    np.testing.assert_allclose(event.impulse, push.impulse, rtol=1e-9)
    assert event.duration == pytest.approx(push.duration)
    assert event.start_ns == round(push.start_time * 1e9)


def test_balance_estimate_message_matches_the_suite_result(pushed_sim: Simulation) -> None:
    """BalanceEstimate built from a suite result carries its six points, flags and energies."""
    robot = load_robot(pushed_sim.path)
    est = BalanceEstimator(robot)
    state = mujoco_to_pinocchio(robot, pushed_sim.data.qpos, pushed_sim.data.qvel)
    result = est.estimate(state.q, state.v, (True, True), pushed_sim.contacts().cop)
    msg = message_to_dict(
        build_message("balance_msgs/msg/BalanceEstimate", balance_estimate_msg(result, 7))
    )
    for p in result.points:
        got = msg[p.name]
        assert got["name"] == p.name and got["status"] == int(p.status)
        assert got["valid"] == p.valid and got["step_needed"] == p.step_needed
        np.testing.assert_allclose([got["point"][a] for a in "xyz"], p.point)
    assert len(msg["support_polygon"]["points"]) == len(result.support_polygon)
    assert msg["sfpe_energy"] == pytest.approx(result.sfpe_energy)
    markers = build_message(
        "visualization_msgs/msg/MarkerArray", balance_markers_msg(result, 7)
    ).markers
    assert {m.ns for m in markers} >= {"balance_points", "support_polygon", "com", "cop"}


def test_gait_targets_message_from_targets() -> None:
    """GaitTargets message: state name, feet enums, pose quaternions from rotation matrices."""
    yaw90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pose = PoseSample(np.array([0.1, 0.2, 0.0]), yaw90, np.zeros(3), np.array([0.0, 0.0, 1.0]))
    targets = GaitTargets(
        time=1.0,
        state=GaitState.SWING,
        stance_foot=Foot.LEFT,
        swing_foot=Foot.RIGHT,
        com_position=np.array([0.0, 0.0, 0.45]),
        com_velocity=np.zeros(3),
        left_foot=pose,
        right_foot=pose,
        reference_estimator="sfpe",
        reference_point=np.array([0.2, -0.1, 0.0]),
        tracking_point=np.array([0.25, -0.1, 0.0]),
        desired_reference=np.zeros(3),
        estimate_ok=True,
        status="ok",
        steps_taken=0,
    )
    msg = build_message("balance_msgs/msg/GaitTargets", gait_targets_msg(targets, 10))
    assert msg.state == "Swing" and msg.stance_foot == 1 and msg.swing_foot == 2
    q = msg.left_foot.orientation
    np.testing.assert_allclose([q.x, q.y, q.z, q.w], [0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    assert msg.left_foot_velocity.angular.z == 1.0
    assert msg.tracking_point.x == 0.25

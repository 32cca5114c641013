"""Whole-body tracking of gait targets (gait/tracking.py) on the bundled biped, kinematically."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.control.whole_body_ik import IkParameters
from balance_estimators.gait.feet import Foot
from balance_estimators.gait.spline import PoseSample
from balance_estimators.gait.state_machine import FootGeometry
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.gait.tracking import FootContactSample, WholeBodyTracker
from balance_estimators.support_polygon import sole_points_from_mjcf

MODEL = Path(__file__).resolve().parents[2] / "sim_bridge" / "models" / "biped.xml"


def _tracker(robot, priority: int) -> WholeBodyTracker:
    geometry = {
        f: FootGeometry(np.asarray(sole_points_from_mjcf(MODEL, f"{f}_foot"), dtype=float))
        for f in ("left", "right")
    }
    return WholeBodyTracker(
        robot,
        geometry["left"],
        geometry["right"],
        IkParameters(dt=0.005, swing_foot_priority=priority),
    )


def _left_lift_targets(robot, tracker: WholeBodyTracker, q, lift: float) -> GaitTargets:
    """Swing of the left foot: hold everything where it is except the left foot, `lift` higher."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    com = np.asarray(pin.centerOfMass(robot.model, data, q), dtype=float).copy()
    L, R = data.oMf[tracker.ik.left_id], data.oMf[tracker.ik.right_id]
    return GaitTargets(
        time=0.0,
        state=GaitState.SWING,
        stance_foot=Foot.RIGHT,
        swing_foot=Foot.LEFT,
        com_position=com,
        com_velocity=np.zeros(3),
        left_foot=PoseSample.at_rest(L.translation + np.array([0.0, 0.0, lift]), L.rotation),
        right_foot=PoseSample.at_rest(R.translation.copy(), R.rotation.copy()),
        reference_estimator="sfpe",
        reference_point=com,
        tracking_point=com,
        desired_reference=com,
        estimate_ok=True,
        status="ok",
        steps_taken=0,
    )


def _stance_leg_velocities(robot, tracker: WholeBodyTracker, q, lift: float) -> np.ndarray:
    """Commanded joint velocities of the stance (right) leg [rad/s] for a left-foot lift."""
    tracker.reset(q)
    contact = FootContactSample(True, 150.0, np.zeros(3))
    left, right = tracker.measure_feet(q, {Foot.LEFT: contact, Foot.RIGHT: contact})
    cmd = tracker.track(q, _left_lift_targets(robot, tracker, q, lift), left, right)
    stance = [i for i, n in enumerate(cmd.joint_names) if n.startswith("right_")]
    return np.asarray(cmd.velocities[stance])


@pytest.mark.parametrize("priority", [1, 3])
def test_swing_foot_is_lifted_by_the_swing_leg_alone_in_single_support(robot, standing, priority):
    """In Swing, a 1 cm lift request of the swing foot does not change the stance leg's joint
    velocity commands with the default swing_foot_priority=3; at priority 1 it does (the stance
    leg helps by extending its knee, the single-support hop)."""
    tracker = _tracker(robot, priority)
    change = _stance_leg_velocities(robot, tracker, standing, 0.01) - _stance_leg_velocities(
        robot, tracker, standing, 0.0
    )
    if priority == 3:
        np.testing.assert_allclose(change, 0.0, atol=1e-6)
    else:
        assert np.max(np.abs(change)) > 1.0


def test_qp_controller_sends_the_qp_torques_and_loads_only_the_stance_foot(robot, standing):
    """controller="qp" in single support: the efforts are the QP's joint torques, only the
    stance (right) sole carries a wrench, and the swing (left) sole is accelerated upwards."""
    geometry = {
        f: FootGeometry(np.asarray(sole_points_from_mjcf(MODEL, f"{f}_foot"), dtype=float))
        for f in ("left", "right")
    }
    tracker = WholeBodyTracker(
        robot, geometry["left"], geometry["right"], IkParameters(dt=0.005), controller="qp"
    )
    tracker.reset(standing)
    contact = FootContactSample(True, 150.0, np.zeros(3))
    left, right = tracker.measure_feet(standing, {Foot.LEFT: contact, Foot.RIGHT: contact})
    targets = _left_lift_targets(robot, tracker, standing, 0.02)
    v = np.zeros(robot.model.nv)
    cmd = tracker.track(standing, targets, left, right, v)
    assert cmd.qp is not None
    assert np.array_equal(cmd.efforts, cmd.qp.torques)
    assert list(cmd.qp.wrenches) == [tracker.ik.right_id]
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, standing)
    pin.updateFramePlacements(robot.model, data)
    J = pin.getFrameJacobian(
        robot.model, data, tracker.ik.left_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    assert (J @ cmd.qp.acceleration)[2] > 1.0  # m/s², towards the 2 cm higher target
    # without the measured velocity the IK command (static feed-forward) is sent
    cmd_ik = tracker.track(standing, targets, left, right)
    assert cmd_ik.qp is None


def test_controller_must_be_ik_or_qp(robot):
    g = FootGeometry(np.asarray(sole_points_from_mjcf(MODEL, "left_foot"), dtype=float))
    with pytest.raises(ValueError, match='"ik" or "qp"'):
        WholeBodyTracker(robot, g, g, controller="torque")

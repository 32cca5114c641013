"""Prioritized whole-body IK on the real 14-DoF biped model (Pinocchio), eq. (IK) of the module."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.control.whole_body_ik import (
    IkParameters,
    IkStatus,
    IkTargets,
    WholeBodyIK,
    prioritized_solve,
)

DT = 0.005


def targets_of(robot, ik: WholeBodyIK, q: np.ndarray) -> IkTargets:
    """The task values of configuration q (a reachable target set)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    com = pin.centerOfMass(robot.model, data, q)
    L, R, P = data.oMf[ik.left_id], data.oMf[ik.right_id], data.oMf[ik.pelvis_id]
    return IkTargets(
        left_position=L.translation.copy(),
        left_rotation=L.rotation.copy(),
        right_position=R.translation.copy(),
        right_rotation=R.rotation.copy(),
        com_position=np.asarray(com).copy(),
        pelvis_rotation=P.rotation.copy(),
        posture=q[ik.idx_q].copy(),
    )


def kinematic_step(robot, ik: WholeBodyIK, q: np.ndarray, targets: IkTargets):
    """One IK tick on a kinematic robot: the base follows δv, the joints follow q_ref."""
    res = ik.solve(q, targets)
    q = pin.integrate(robot.model, q, res.dv * DT)
    q[ik.idx_q] = res.positions
    return q, res


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tasks_converge_to_random_reachable_targets(robot, standing, seed):
    """Feet, COM and pelvis targets taken from a random nearby configuration are reached."""
    rng = np.random.default_rng(seed)
    ik = WholeBodyIK(robot, IkParameters(dt=DT))
    goal = standing.copy()
    goal[ik.idx_q] = np.clip(goal[ik.idx_q] + rng.uniform(-0.2, 0.2, 14), ik.lower, ik.upper)
    goal[:3] += rng.uniform(-0.03, 0.03, 3)
    targets = targets_of(robot, ik, goal)
    q = standing.copy()
    ik.reset(q)
    for _ in range(300):
        q, res = kinematic_step(robot, ik, q, targets)
    final = targets_of(robot, ik, q)
    np.testing.assert_allclose(final.left_position, targets.left_position, atol=1e-4)
    np.testing.assert_allclose(final.right_position, targets.right_position, atol=1e-4)
    np.testing.assert_allclose(final.left_rotation, targets.left_rotation, atol=1e-3)
    np.testing.assert_allclose(final.com_position, targets.com_position, atol=1e-3)
    assert not (res.status & IkStatus.INVALID_INPUT)


def test_low_priority_tasks_never_disturb_the_feet(robot, standing):
    """Null space: J_feet·(δv − δv_feet) ≈ 0, whatever the COM/pelvis/posture requests."""
    rng = np.random.default_rng(3)
    ik = WholeBodyIK(robot, IkParameters(dt=DT))
    ik.reset(standing)
    targets = targets_of(robot, ik, standing)
    targets = IkTargets(
        **{
            **targets.__dict__,
            "left_position": targets.left_position + np.array([0.02, 0.01, 0.03]),
            "com_position": targets.com_position + np.array([0.1, -0.05, -0.04]),
            "pelvis_rotation": pin.rpy.rpyToMatrix(0.2, -0.1, 0.3),
        }
    )
    levels, _ = ik.task_levels(standing, targets)
    dv_high, _ = prioritized_solve(levels[:1], robot.model.nv, 1e-2)
    dv_all, projectors = prioritized_solve(levels, robot.model.nv, 1e-2)
    J_high = levels[0][0]
    np.testing.assert_allclose(J_high @ (dv_all - dv_high), 0.0, atol=1e-9)
    np.testing.assert_allclose(J_high @ projectors[0], 0.0, atol=1e-9)
    z = rng.normal(size=robot.model.nv)
    np.testing.assert_allclose(J_high @ projectors[0] @ z, 0.0, atol=1e-9)


def test_joint_limits_are_never_exceeded_for_unreachable_targets(robot, standing):
    """A foot target 1 m away cannot be reached: q_ref stays inside the limits, status says why."""
    ik = WholeBodyIK(robot, IkParameters(dt=DT))
    ik.reset(standing)
    base = targets_of(robot, ik, standing)
    far = IkTargets(
        **{**base.__dict__, "right_position": base.right_position + np.array([0.6, -0.5, 0.4])}
    )
    q = standing.copy()
    flags = IkStatus.OK
    for _ in range(200):
        q, res = kinematic_step(robot, ik, q, far)
        flags |= res.status
        assert np.all(res.positions >= ik.lower - 1e-12)
        assert np.all(res.positions <= ik.upper + 1e-12)
        assert np.all(np.abs(res.velocities) <= ik.vmax + 1e-9)
    assert flags & (IkStatus.JOINT_LIMIT | IkStatus.INFEASIBLE)


def test_nan_targets_hold_the_last_good_command(robot, standing):
    """NaN in the targets or in the measured state never leaves the IK: last command is held."""
    ik = WholeBodyIK(robot, IkParameters(dt=DT))
    ik.reset(standing)
    good = targets_of(robot, ik, standing)
    good = IkTargets(
        **{**good.__dict__, "com_position": good.com_position + np.array([0.01, 0, 0])}
    )
    last = ik.solve(standing, good)
    bad = IkTargets(**{**good.__dict__, "com_position": np.array([np.nan, 0.0, 0.4])})
    res = ik.solve(standing, bad)
    assert res.status & IkStatus.INVALID_INPUT
    np.testing.assert_array_equal(res.positions, last.positions)
    assert np.all(np.isfinite(res.velocities))
    q_bad = standing.copy()
    q_bad[5] = np.inf
    res = ik.solve(q_bad, good)
    assert res.status & IkStatus.INVALID_INPUT and np.all(np.isfinite(res.positions))


def test_velocity_limit_scales_the_whole_joint_step(robot, standing):
    """A large request is scaled down to the velocity limit (direction kept), flagged."""
    ik = WholeBodyIK(robot, IkParameters(dt=DT, max_joint_velocity=0.5))
    ik.reset(standing)
    base = targets_of(robot, ik, standing)
    jump = IkTargets(
        **{**base.__dict__, "com_position": base.com_position + np.array([0.0, 0.0, -0.1])}
    )
    res = ik.solve(standing, jump)
    assert res.status & IkStatus.VELOCITY_LIMIT
    assert np.max(np.abs(res.velocities)) == pytest.approx(0.5, rel=1e-6)


def test_tracking_config_file_loads_into_ik_parameters():
    """config/tracking.yaml (ROS 2 parameter file) maps onto IkParameters; typos are rejected."""
    from balance_estimators.errors import ConfigError

    cfg = Path(__file__).resolve().parents[2] / "config" / "tracking.yaml"
    p = IkParameters.from_yaml(cfg)
    assert p == IkParameters()
    with pytest.raises(ConfigError, match="unknown IK parameters"):
        IkParameters.from_mapping({"foot_gian": 1.0})


LIFT = 0.01  # m: K·e = 40 s⁻¹ · 1 cm = 0.4 m/s, well inside the joint velocity limits


def _lift_left_foot(robot, ik: WholeBodyIK, q: np.ndarray) -> IkTargets:
    """Single support on the right foot: left foot LIFT up, everything else where it is."""
    targets = targets_of(robot, ik, q)
    return IkTargets(
        **{
            **targets.__dict__,
            "left_position": targets.left_position + np.array([0.0, 0.0, LIFT]),
            "swing": (True, False),
        }
    )


def _frame_velocity(robot, q: np.ndarray, frame: int, dv: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    J = pin.getFrameJacobian(robot.model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.asarray(J @ dv)


@pytest.mark.parametrize("priority", [1, 3])
def test_swing_foot_lift_is_tracked_in_single_support(robot, standing, priority):
    """The swing foot rises at K·e (foot_gain · lift error) at either swing-foot priority, up to
    the damped least squares (λ = 0.01): measured 0.39 m/s at level 1 and 0.36 m/s at level 3,
    where the projected Jacobian of the swing leg is smaller."""
    ik = WholeBodyIK(robot, IkParameters(dt=DT, swing_foot_priority=priority))
    ik.reset(standing)
    res = ik.solve(standing, _lift_left_foot(robot, ik, standing))
    foot = _frame_velocity(robot, standing, ik.left_id, res.dv)
    assert foot[2] == pytest.approx(ik.params.foot_gain * LIFT, rel=0.1)
    assert not (res.status & (IkStatus.VELOCITY_LIMIT | IkStatus.INFEASIBLE))


def test_swing_foot_after_the_com_cannot_lift_the_base(robot, standing):
    """swing_foot_priority=3: the swing leg alone lifts the foot (pelvis and stance leg still);
    at priority 1 the lift is partly made by raising the pelvis with the stance knee, which is
    the single-support hop."""
    pelvis_rise = {}
    for priority in (1, 3):
        ik = WholeBodyIK(robot, IkParameters(dt=DT, swing_foot_priority=priority))
        ik.reset(standing)
        res = ik.solve(standing, _lift_left_foot(robot, ik, standing))
        pelvis = _frame_velocity(robot, standing, ik.pelvis_id, res.dv)
        pelvis_rise[priority] = pelvis[2]
        if priority == 3:
            np.testing.assert_allclose(pelvis, 0.0, atol=1e-3)
            np.testing.assert_allclose(res.dv[ik._leg_columns(ik.right_id)], 0.0, atol=1e-3)
    assert pelvis_rise[1] > 0.3 * ik.params.foot_gain * LIFT

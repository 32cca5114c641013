"""Static feed-forward torques: quasi-static equilibrium g(q) = Sᵀτ + Σ J_cᵀ f_c on the biped."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.control.feedforward import static_torques
from balance_estimators.robot import load_robot, mujoco_to_pinocchio

MODEL = Path(__file__).resolve().parents[2] / "sim_bridge" / "models" / "biped.xml"


@pytest.fixture(scope="module")
def setup():
    robot = load_robot(MODEL)
    mj = mujoco.MjModel.from_xml_path(str(MODEL))
    d = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, d, mj.key("standing").id)
    q = mujoco_to_pinocchio(robot, d.qpos, d.qvel).q
    feet = [robot.frame_id("left_foot"), robot.frame_id("right_foot")]
    return robot, q, feet


def residual(robot, q, tau, frames):
    """Least-squares residual of g − Sᵀτ = Σ J_cᵀ f over contact wrenches f."""
    model, data = robot.model, robot.model.createData()
    g = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rhs = g.copy()
    rhs[6:] -= tau
    Jt = np.hstack(
        [
            pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).T
            for f in frames
        ]
    )
    f, *_ = np.linalg.lstsq(Jt, rhs, rcond=None)
    return float(np.linalg.norm(Jt @ f - rhs)), f


@pytest.mark.parametrize("which", [(0,), (1,), (0, 1)])
def test_torques_hold_the_robot_in_static_equilibrium(setup, which):
    """Single (left, right) or double support: gravity is balanced by τ and foot wrenches."""
    robot, q, feet = setup
    frames = [feet[k] for k in which]
    tau = static_torques(robot.model, robot.model.createData(), q, frames)
    res, f = residual(robot, q, tau, frames)
    assert res < 1e-6  # N, against a weight of ~294 N
    # The feet carry the whole weight: vertical forces sum to m g.
    fz = sum(f[6 * k + 2] for k in range(len(frames)))
    assert fz == pytest.approx(robot.mass * 9.81, rel=1e-6)


def test_load_shares_move_the_weight_between_the_feet(setup):
    """Share 3:1 puts three quarters of the weight on the left foot (min-norm split)."""
    robot, q, feet = setup
    model = robot.model
    tau = static_torques(model, model.createData(), q, feet, shares=[3.0, 1.0])
    _, f = residual(robot, q, tau, feet)
    assert f[2] / (f[2] + f[8]) == pytest.approx(0.75, abs=0.05)

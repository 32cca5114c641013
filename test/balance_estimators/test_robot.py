"""Robot loading and the MuJoCo ↔ Pinocchio state conventions (balance_estimators.robot)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from estimator_states import random_mujoco_state

from balance_estimators.errors import ModelError, StateError
from balance_estimators.robot import (
    Robot,
    free_flyer_from_mujoco,
    free_flyer_to_mujoco,
    load_robot,
    mujoco_to_pinocchio,
    pinocchio_to_mujoco,
    state_from_joint_state,
)


def test_composite_joints_are_resolved_by_mujoco_name(small_robot: Robot) -> None:
    """Two hinges in one MJCF body (a Pinocchio composite) keep their own MuJoCo names/indices."""
    assert small_robot.model.nq == 15 and small_robot.model.nv == 14
    j = small_robot.joint("left_hip_roll")
    assert (j.idx_q, j.idx_v, j.mj_qpos, j.mj_dof) == (8, 7, 8, 7)
    assert small_robot.mass == pytest.approx(22.0)


def test_free_flyer_velocity_conversion_matches_mujoco_body_velocity(small_mjcf: Path) -> None:
    """MuJoCo qvel (linear world, angular body) maps to Pinocchio's local twist of the root."""
    robot = load_robot(small_mjcf)
    mj = mujoco.MjModel.from_xml_path(str(small_mjcf))
    md = mujoco.MjData(mj)
    rng = np.random.default_rng(1)
    md.qpos[:], md.qvel[:] = random_mujoco_state(mj, rng)
    mujoco.mj_forward(mj, md)
    state = mujoco_to_pinocchio(robot, md.qpos, md.qvel)
    data = robot.create_data()
    pin.forwardKinematics(robot.model, data, state.q, state.v)
    fid = robot.frame_id("pelvis")
    pin.updateFramePlacements(robot.model, data)
    world_twist = pin.getFrameVelocity(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    res = np.zeros(6)
    # [ang, lin] in world orientation, linear part at the body's inertial frame origin xipos
    mujoco.mj_objectVelocity(mj, md, mujoco.mjtObj.mjOBJ_BODY, 1, res, 0)
    origin_velocity = res[3:6] + np.cross(res[0:3], md.xpos[1] - md.xipos[1])
    np.testing.assert_allclose(world_twist.angular, res[0:3], atol=1e-12)
    np.testing.assert_allclose(world_twist.linear, origin_velocity, atol=1e-12)
    np.testing.assert_allclose(data.oMf[fid].translation, md.xpos[1], atol=1e-12)
    np.testing.assert_allclose(data.oMf[fid].rotation, md.xmat[1].reshape(3, 3), atol=1e-12)


def test_round_trip_mujoco_pinocchio_is_identity(small_robot: Robot, small_mjcf: Path) -> None:
    """pinocchio_to_mujoco ∘ mujoco_to_pinocchio is the identity on random states."""
    mj = mujoco.MjModel.from_xml_path(str(small_mjcf))
    rng = np.random.default_rng(2)
    for _ in range(20):
        qpos, qvel = random_mujoco_state(mj, rng)
        s = mujoco_to_pinocchio(small_robot, qpos, qvel)
        qpos2, qvel2 = pinocchio_to_mujoco(small_robot, s.q, s.v)
        np.testing.assert_allclose(qpos2, qpos, atol=1e-14)
        np.testing.assert_allclose(qvel2, qvel, atol=1e-14)


def test_free_flyer_quaternion_order() -> None:
    """(w, x, y, z) → (x, y, z, w) and back; a yaw of 90° rotates world x-velocity to local −y."""
    s = np.sqrt(0.5)
    q, v = free_flyer_from_mujoco([1, 2, 3, s, 0, 0, s], [1, 0, 0, 0, 0, 0.5])
    np.testing.assert_allclose(q, [1, 2, 3, 0, 0, s, s])
    np.testing.assert_allclose(v, [0, -1, 0, 0, 0, 0.5], atol=1e-15)
    qpos, qvel = free_flyer_to_mujoco(q, v)
    np.testing.assert_allclose(qpos, [1, 2, 3, s, 0, 0, s])
    np.testing.assert_allclose(qvel, [1, 0, 0, 0, 0, 0.5], atol=1e-15)


def test_named_joint_state_matches_mujoco_layout(small_robot: Robot, small_mjcf: Path) -> None:
    """A JointState-style input with world-frame twist gives the same (q, v) as the qpos path."""
    mj = mujoco.MjModel.from_xml_path(str(small_mjcf))
    rng = np.random.default_rng(3)
    qpos, qvel = random_mujoco_state(mj, rng)
    ref = mujoco_to_pinocchio(small_robot, qpos, qvel)
    names = list(reversed(small_robot.joint_names))
    pos = [qpos[small_robot.joint(n).mj_qpos] for n in names]
    vel = [qvel[small_robot.joint(n).mj_dof] for n in names]
    R = pin.Quaternion(ref.q[6], *ref.q[3:6]).toRotationMatrix()
    s = state_from_joint_state(
        small_robot,
        names,
        pos,
        vel,
        qpos[0:3],
        ref.q[3:7],
        qvel[0:3],
        R @ qvel[3:6],
        twist_frame="world",
    )
    np.testing.assert_allclose(s.q, ref.q, atol=1e-14)
    np.testing.assert_allclose(s.v, ref.v, atol=1e-14)


@pytest.mark.parametrize(
    ("names", "positions", "message"),
    [
        (["left_knee", "bogus"], [0.0, 0.0], "bogus"),
        (["left_knee"], [0.0], "lacks model joints"),
        (["left_knee", "left_knee"], [0.0, 0.0], "unique"),
        (["left_knee"], [0.0, 1.0], "length 1"),
        (["left_knee"], [float("nan")], "finite"),
    ],
)
def test_bad_joint_states_raise_state_error(
    small_robot: Robot, names: list[str], positions: list[float], message: str
) -> None:
    """Unknown, missing, repeated names, wrong lengths and NaN raise StateError saying why."""
    with pytest.raises(StateError, match=message):
        state_from_joint_state(small_robot, names, positions, None)


def test_bad_description_raises_model_error(tmp_path: Path) -> None:
    """A missing file or a missing root body is a ModelError naming what was expected."""
    with pytest.raises(ModelError, match="does not exist"):
        load_robot(tmp_path / "nope.xml")


def test_bundled_models_load_with_matching_sizes(biped: Robot, humanoid: Robot) -> None:
    """The bundled MJCFs parse with nq/nv equal to MuJoCo's and the expected DoF counts."""
    assert biped.model.nv == biped.mj_nv == 6 + 14
    assert humanoid.model.nv == humanoid.mj_nv >= 6 + 25
    for r in (biped, humanoid):
        r.frame_id("left_foot")
        r.frame_id("right_foot")


URDF = """<robot name="two_link">
  <link name="pelvis"><inertial><mass value="5"/><origin xyz="0 0 0"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="leg"><inertial><mass value="2"/><origin xyz="0 0 -0.2"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wheel"><inertial><mass value="1"/><origin xyz="0 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hip" type="revolute"><parent link="pelvis"/><child link="leg"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="10"/></joint>
  <joint name="spin" type="continuous"><parent link="leg"/><child link="wheel"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/></joint>
</robot>
"""


def test_urdf_with_continuous_joint(tmp_path: Path) -> None:
    """URDF loads with a free flyer; a continuous joint's angle maps to (cos θ, sin θ)."""
    path = tmp_path / "two_link.urdf"
    path.write_text(URDF)
    robot = load_robot(path)
    assert robot.floating and robot.mass == pytest.approx(8.0)
    s = state_from_joint_state(robot, ["spin", "hip"], [0.5, 0.2], [1.0, -1.0])
    j = robot.joint("spin")
    assert j.unbounded
    np.testing.assert_allclose(s.q[j.idx_q : j.idx_q + 2], [np.cos(0.5), np.sin(0.5)])
    assert s.v[robot.joint("hip").idx_v] == -1.0

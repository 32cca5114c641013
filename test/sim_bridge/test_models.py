"""The bundled MJCF models: MuJoCo and Pinocchio see the same robot, keyframes are as documented."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.robot import load_robot, mujoco_to_pinocchio
from sim_bridge.keyframes import FootTarget, KeyframeSpec, model_specs, sole_depth, solve_keyframe

MODELS = Path(__file__).resolve().parents[2] / "sim_bridge" / "models"
NAMES = ("biped", "humanoid")
KEYFRAMES = {"biped": ("standing", "staggered"), "humanoid": ("standing", "single_support_left")}


def _random_states(model: mujoco.MjModel, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` random (qpos, qvel): base anywhere, any orientation, joints inside their ranges."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        qpos = np.zeros(model.nq)
        qpos[:3] = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
        qpos[7:] = rng.uniform(lo, hi)
        out.append((qpos, rng.normal(size=model.nv)))
    return out


@pytest.mark.parametrize("name", NAMES)
def test_same_kinematic_tree(name: str) -> None:
    """Pinocchio and MuJoCo parse the same joints, in the same order, with equal nq/nv."""
    path = MODELS / f"{name}.xml"
    mj = mujoco.MjModel.from_xml_path(str(path))
    robot = load_robot(path)
    mj_names = tuple(mj.joint(j).name for j in range(1, mj.njnt))
    assert mj.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert robot.joint_names == mj_names
    assert tuple(robot.model.names)[2:] == mj_names  # one hinge per body: no composites
    assert (robot.model.nq, robot.model.nv) == (mj.nq, mj.nv)
    assert [j.idx_q for j in robot.joints] == list(range(7, mj.nq))


def test_degrees_of_freedom() -> None:
    """The biped has 14 actuated DoF; the humanoid at least 25; every joint has one actuator."""
    for name, lo in (("biped", 14), ("humanoid", 25)):
        mj = mujoco.MjModel.from_xml_path(str(MODELS / f"{name}.xml"))
        assert mj.nv - 6 >= lo
        assert name != "biped" or mj.nv - 6 == 14
        assert mj.nu == mj.nv - 6
        assert sorted(mj.actuator_trnid[:, 0]) == list(range(1, mj.njnt))


@pytest.mark.parametrize("name", NAMES)
def test_same_mass_com_and_inertia(name: str) -> None:
    """Total mass, COM and the joint-space mass matrix agree to 1e-9 at random configurations.

    The mass matrices are compared in one velocity convention: MuJoCo's free-joint linear
    velocity is in the world frame, Pinocchio's in the base frame, so with T = diag(R, I, …)
    (v_mj = T v_pin) M_pin = Tᵀ M_mj T. MuJoCo's M includes the joint armature; so does
    Pinocchio's crba (model.armature is parsed from the same attribute).
    """
    path = MODELS / f"{name}.xml"
    mj = mujoco.MjModel.from_xml_path(str(path))
    md = mujoco.MjData(mj)
    robot = load_robot(path)
    pd = robot.create_data()
    assert abs(pin.computeTotalMass(robot.model) - mj.body_mass.sum()) < 1e-9
    np.testing.assert_allclose(robot.model.armature[6:], mj.dof_armature[6:], atol=0)
    for qpos, qvel in _random_states(mj, 20, seed=1):
        md.qpos[:], md.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj, md)
        state = mujoco_to_pinocchio(robot, qpos, qvel)
        com = pin.centerOfMass(robot.model, pd, state.q, state.v)
        np.testing.assert_allclose(com, md.subtree_com[0], atol=1e-9, rtol=0)
        mujoco.mj_subtreeVel(mj, md)
        np.testing.assert_allclose(pd.vcom[0], md.subtree_linvel[0], atol=1e-9, rtol=0)
        M_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, md, M_mj)
        T = np.eye(mj.nv)
        T[:3, :3] = md.xmat[1].reshape(3, 3)
        M_pin = pin.crba(robot.model, pd, state.q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(M_pin, T.T @ M_mj @ T, atol=1e-9, rtol=0)


@pytest.mark.parametrize("name", NAMES)
def test_keyframes_rest_flat_on_ground(name: str) -> None:
    """Each keyframe: grounded soles flat, within 1 mm of z = 0 and touching; COM over support.

    Standing keyframes have the COM ground projection at the midpoint of the sole centres;
    ``staggered`` has the left sole ahead of the right; ``single_support_left`` has the COM
    over the left sole centre and the right sole lifted.
    """
    mj = mujoco.MjModel.from_xml_path(str(MODELS / f"{name}.xml"))
    md = mujoco.MjData(mj)
    for key in KEYFRAMES[name]:
        mujoco.mj_resetDataKeyframe(mj, md, mj.key(key).id)
        mujoco.mj_forward(mj, md)
        assert np.all(md.qvel == 0.0)
        left, right = md.site("left_sole"), md.site("right_sole")
        grounded = [left] if key == "single_support_left" else [left, right]
        for site in grounded:
            np.testing.assert_allclose(site.xmat, np.eye(3).ravel(), atol=1e-7)
            assert -1e-3 < site.xpos[2] < 0.0
        com_xy = md.subtree_com[0, :2]
        target = np.mean([s.xpos[:2] for s in grounded], axis=0)
        np.testing.assert_allclose(com_xy, target, atol=1e-6)
        feet = {mj.body(f"{s}_foot").id for s in ("left", "right")}
        touching = {mj.geom_bodyid[md.contact.geom[i]].max() for i in range(md.ncon)}
        assert touching == {mj.body(f"{s.name.split('_')[0]}_foot").id for s in grounded}
        assert touching <= feet
        if key == "staggered":
            assert left.xpos[0] - right.xpos[0] > 0.1
        if key == "single_support_left":
            assert right.xpos[2] > 0.05


@pytest.mark.parametrize("name", NAMES)
def test_pinocchio_reads_the_keyframes(name: str) -> None:
    """Pinocchio's referenceConfigurations hold every keyframe, quaternion reordered (xyzw)."""
    path = MODELS / f"{name}.xml"
    mj = mujoco.MjModel.from_xml_path(str(path))
    robot = load_robot(path)
    for key in KEYFRAMES[name]:
        qpos = mj.key(key).qpos
        q_pin = np.asarray(robot.model.referenceConfigurations[key])
        expected = mujoco_to_pinocchio(robot, qpos, np.zeros(mj.nv)).q
        np.testing.assert_allclose(q_pin, expected, atol=1e-12)


def test_biped_standing_keyframe_is_the_solver_output() -> None:
    """The committed biped `standing` keyframe is what sim_bridge.keyframes solves (to 1e-8):
    soles flat at the static contact depth, COM over the midpoint of the sole centres."""
    mj = mujoco.MjModel.from_xml_path(str(MODELS / "biped.xml"))
    spec = model_specs()["biped"][0]
    depth = sole_depth(mj, solve_keyframe(mj, spec))
    lowered = tuple(FootTarget(f.site, (*f.position[:2], f.position[2] - depth)) for f in spec.feet)
    qpos = solve_keyframe(mj, KeyframeSpec(spec.name, lowered, spec.com_xy, spec.posture))
    np.testing.assert_allclose(mj.key("standing").qpos, qpos, atol=1e-8)

"""Robot description loading and the MuJoCo ↔ Pinocchio state conventions.

This module is THE one place where simulator conventions meet the estimator's model:

* MuJoCo free joint: ``qpos = [p (3), quat (w, x, y, z)]``; ``qvel = [ṗ in the WORLD frame (3),
  ω in the BODY frame (3)]``.
* Pinocchio free flyer: ``q = [p (3), quat (x, y, z, w)]``; ``v = [R^T ṗ (3), ω (3)]``, i.e. the
  spatial velocity of the root frame expressed in the LOCAL (root) frame.

So with ``R`` the root orientation: ``v_lin = R^T qvel_lin``, ``v_ang = qvel_ang`` and back
``qvel_lin = R v_lin``. Positions in m, orientations as unit quaternions, velocities in m/s and
rad/s.

Pinocchio's MJCF parser merges several joints of one MJCF body into one composite joint named
``Composite_<first joint>``; the joint-name map below resolves the individual MuJoCo joint names
inside such composites, so callers always use the names written in the description file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ModelError, StateError

__all__ = [
    "JointIndex",
    "Robot",
    "RobotState",
    "free_flyer_from_mujoco",
    "free_flyer_to_mujoco",
    "load_robot",
    "mujoco_to_pinocchio",
    "pinocchio_to_mujoco",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "state_from_joint_state",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class JointIndex:
    """Where one named 1-DoF joint lives in Pinocchio's (q, v) and MuJoCo's (qpos, qvel).

    ``unbounded`` joints (URDF ``continuous``) use two configuration entries (cos θ, sin θ).
    ``mj_qpos``/``mj_dof`` are ``-1`` when the description was not loaded from MJCF.
    """

    name: str
    idx_q: int
    idx_v: int
    unbounded: bool = False
    mj_qpos: int = -1
    mj_dof: int = -1


@dataclass(frozen=True)
class RobotState:
    """A Pinocchio configuration ``q`` (nq) and velocity ``v`` (nv), free flyer first."""

    q: FloatArray
    v: FloatArray


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot description: Pinocchio model plus the joint-name map.

    Attributes:
        model: the Pinocchio model (free flyer as joint 1 when ``floating``).
        name: model name.
        joints: the named 1-DoF joints in Pinocchio order.
        root_body: name of the floating-base body (e.g. ``pelvis``).
        floating: whether joint 1 is a free flyer.
        mass: total mass, kg.
        source: the description file.
        mj_nq, mj_nv: MuJoCo's sizes (``-1`` for URDF).
    """

    model: pin.Model
    name: str
    joints: tuple[JointIndex, ...]
    root_body: str
    floating: bool
    mass: float
    source: Path
    mj_nq: int = -1
    mj_nv: int = -1

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the 1-DoF joints, in Pinocchio order."""
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> JointIndex:
        """The index record of joint ``name``; raises StateError naming the known joints."""
        for j in self.joints:
            if j.name == name:
                return j
        raise StateError(
            f'joint "{name}" is not in the model; known joints: {list(self.joint_names)}'
        ) from None

    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of body/frame ``name``; raises ModelError if it does not exist."""
        if not self.model.existFrame(name):
            known = [f.name for f in self.model.frames]
            raise ModelError(f'frame "{name}" is not in the model; known frames: {known}')
        return int(self.model.getFrameId(name))

    def create_data(self) -> pin.Data:
        """A fresh Pinocchio data object for this model."""
        return self.model.createData()

    def neutral(self) -> RobotState:
        """Neutral configuration (identity base orientation) with zero velocity."""
        return RobotState(np.asarray(pin.neutral(self.model), dtype=float), np.zeros(self.model.nv))


def quat_wxyz_to_xyzw(quat: ArrayLike) -> FloatArray:
    """Reorder a quaternion (w, x, y, z) → (x, y, z, w); works on (..., 4) arrays."""
    a = np.asarray(quat, dtype=float)
    return np.concatenate([a[..., 1:4], a[..., 0:1]], axis=-1)


def quat_xyzw_to_wxyz(quat: ArrayLike) -> FloatArray:
    """Reorder a quaternion (x, y, z, w) → (w, x, y, z); works on (..., 4) arrays."""
    a = np.asarray(quat, dtype=float)
    return np.concatenate([a[..., 3:4], a[..., 0:3]], axis=-1)


def _rotation_xyzw(quat: FloatArray) -> FloatArray:
    """Rotation matrix (3×3) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(c) for c in quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _unit_quaternion(quat: ArrayLike, what: str) -> FloatArray:
    a = _finite_vector(quat, 4, what)
    n = float(np.linalg.norm(a))
    if not 0.9 < n < 1.1:
        raise StateError(f"{what} must be a unit quaternion; got norm {n:.6g}")
    return a / n


def _finite_vector(x: ArrayLike, n: int, what: str) -> FloatArray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape[0] != n:
        raise StateError(f"{what} must have length {n}; got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        raise StateError(f"{what} must be finite; got {a.tolist()}")
    return a


def free_flyer_from_mujoco(qpos7: ArrayLike, qvel6: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """MuJoCo free joint (p, quat wxyz; ṗ world, ω body) → Pinocchio free flyer (q7, v6 local).

    ``v_lin = R^T ṗ_world``, ``v_ang = ω_body``; units m, m/s, rad/s.
    """
    qp = _finite_vector(qpos7, 7, "free-joint qpos")
    qv = _finite_vector(qvel6, 6, "free-joint qvel")
    quat = quat_wxyz_to_xyzw(_unit_quaternion(qp[3:7], "free-joint quaternion (w, x, y, z)"))
    R = _rotation_xyzw(quat)
    q = np.concatenate([qp[0:3], quat])
    v = np.concatenate([R.T @ qv[0:3], qv[3:6]])
    return q, v


def free_flyer_to_mujoco(q7: ArrayLike, v6: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Pinocchio free flyer (q7 with quat xyzw, v6 local) → MuJoCo free joint (qpos7, qvel6).

    Inverse of :func:`free_flyer_from_mujoco`: ``ṗ_world = R v_lin``, ``ω_body = v_ang``.
    """
    q = _finite_vector(q7, 7, "free-flyer q")
    v = _finite_vector(v6, 6, "free-flyer v")
    quat = _unit_quaternion(q[3:7], "free-flyer quaternion (x, y, z, w)")
    R = _rotation_xyzw(quat)
    qpos = np.concatenate([q[0:3], quat_xyzw_to_wxyz(quat)])
    qvel = np.concatenate([R @ v[0:3], v[3:6]])
    return qpos, qvel


def _joint_indices_mjcf(model: pin.Model, path: Path) -> tuple[list[JointIndex], int, int]:
    import mujoco

    try:
        mj = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ModelError(f"MuJoCo could not load {path}: {exc}") from None
    hinge_like = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    free = int(mujoco.mjtJoint.mjJNT_FREE)
    # joints of each body, in MJCF order (Pinocchio composites follow this order)
    body_joints: dict[int, list[int]] = {}
    for j in range(mj.njnt):
        body_joints.setdefault(int(mj.jnt_bodyid[j]), []).append(j)
    out: list[JointIndex] = []
    for j in range(mj.njnt):
        jtype = int(mj.jnt_type[j])
        name = mj.joint(j).name
        if jtype == free:
            if j != 0:
                raise ModelError(
                    f'free joint "{name}" is not the root joint; only one is supported'
                )
            continue
        if jtype not in hinge_like:
            raise ModelError(f'joint "{name}" has an unsupported type {jtype} (hinge/slide only)')
        siblings = body_joints[int(mj.jnt_bodyid[j])]
        k = siblings.index(j)
        if len(siblings) == 1:
            if not model.existJointName(name):
                raise ModelError(f'MuJoCo joint "{name}" has no Pinocchio counterpart in {path}')
            pj = model.joints[model.getJointId(name)]
            idx_q, idx_v = pj.idx_q, pj.idx_v
        else:
            comp_name = "Composite_" + mj.joint(siblings[0]).name
            if not model.existJointName(comp_name):
                raise ModelError(
                    f'MuJoCo joint "{name}" (body with {len(siblings)} joints) has no Pinocchio '
                    f'composite "{comp_name}" in {path}'
                )
            sub = model.joints[model.getJointId(comp_name)].extract().joints[k]
            idx_q, idx_v = sub.idx_q, sub.idx_v
        out.append(
            JointIndex(
                name=name,
                idx_q=int(idx_q),
                idx_v=int(idx_v),
                mj_qpos=int(mj.jnt_qposadr[j]),
                mj_dof=int(mj.jnt_dofadr[j]),
            )
        )
    mj_mass = float(np.sum(mj.body_mass))
    pin_mass = float(pin.computeTotalMass(model))
    if abs(mj_mass - pin_mass) > 1e-9 * max(1.0, mj_mass):
        raise ModelError(f"{path}: Pinocchio mass {pin_mass} kg differs from MuJoCo's {mj_mass} kg")
    return out, int(mj.nq), int(mj.nv)


def _joint_indices_urdf(model: pin.Model, floating: bool) -> list[JointIndex]:
    out: list[JointIndex] = []
    first = 2 if floating else 1
    for jid in range(first, model.njoints):
        jm = model.joints[jid]
        name = model.names[jid]
        if jm.nv != 1 or jm.nq not in (1, 2):
            raise ModelError(f'joint "{name}" has nq={jm.nq}, nv={jm.nv}; only 1-DoF supported')
        out.append(JointIndex(name, int(jm.idx_q), int(jm.idx_v), unbounded=jm.nq == 2))
    return out


def load_robot(path: str | Path, *, root_body: str = "pelvis", floating: bool = True) -> Robot:
    """Load an MJCF (``.xml``) or URDF (``.urdf``) robot description.

    MJCF is parsed by ``pin.buildModelFromMJCF`` and cross-checked against MuJoCo (nq, nv, total
    mass); its joint-name map resolves Pinocchio composites. A description without a free joint
    gets a Pinocchio free flyer when ``floating``.

    Raises:
        ModelError: the file is missing or unreadable, or Pinocchio and MuJoCo disagree.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"robot description {p} does not exist; expected an MJCF or URDF file")
    mj_nq = mj_nv = -1
    try:
        if p.suffix.lower() == ".urdf":
            model = (
                pin.buildModelFromUrdf(str(p), pin.JointModelFreeFlyer())
                if floating
                else pin.buildModelFromUrdf(str(p))
            )
        else:
            model = pin.buildModelFromMJCF(str(p))
            if floating and (model.njoints < 2 or model.joints[1].nq != 7):
                model = pin.buildModelFromMJCF(str(p), pin.JointModelFreeFlyer())
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with the parser's text
        raise ModelError(f"Pinocchio could not load {p}: {exc}") from None
    is_floating = model.njoints >= 2 and model.joints[1].nq == 7 and model.joints[1].nv == 6
    if floating and not is_floating:
        raise ModelError(
            f"{p}: expected a free-flyer root joint; got {model.joints[1].shortname()}"
        )
    if p.suffix.lower() == ".urdf":
        joints = _joint_indices_urdf(model, is_floating)
    else:
        joints, mj_nq, mj_nv = _joint_indices_mjcf(model, p)
        if (mj_nq, mj_nv) != (model.nq, model.nv):
            raise ModelError(
                f"{p}: Pinocchio parsed nq={model.nq}, nv={model.nv} but MuJoCo has "
                f"nq={mj_nq}, nv={mj_nv}; the MJCF parser dropped or merged joints"
            )
    if not model.existFrame(root_body):
        raise ModelError(
            f'root body "{root_body}" is not in {p}; bodies: {[f.name for f in model.frames]}'
        )
    return Robot(
        model=model,
        name=str(model.name),
        joints=tuple(joints),
        root_body=root_body,
        floating=is_floating,
        mass=float(pin.computeTotalMass(model)),
        source=p,
        mj_nq=mj_nq,
        mj_nv=mj_nv,
    )


def mujoco_to_pinocchio(robot: Robot, qpos: ArrayLike, qvel: ArrayLike) -> RobotState:
    """MuJoCo ``(qpos, qvel)`` of the same MJCF → Pinocchio ``(q, v)``.

    Raises:
        StateError: wrong lengths, NaN/inf, non-unit root quaternion, or a URDF robot.
    """
    if robot.mj_nq < 0:
        raise StateError(f"{robot.source} was not loaded from MJCF; no MuJoCo layout is known")
    qp = _finite_vector(qpos, robot.mj_nq, "qpos")
    qv = _finite_vector(qvel, robot.mj_nv, "qvel")
    q = np.zeros(robot.model.nq)
    v = np.zeros(robot.model.nv)
    if robot.floating:
        q[0:7], v[0:6] = free_flyer_from_mujoco(qp[0:7], qv[0:6])
    for j in robot.joints:
        q[j.idx_q] = qp[j.mj_qpos]
        v[j.idx_v] = qv[j.mj_dof]
    return RobotState(q, v)


def pinocchio_to_mujoco(robot: Robot, q: ArrayLike, v: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Pinocchio ``(q, v)`` → MuJoCo ``(qpos, qvel)``; inverse of :func:`mujoco_to_pinocchio`."""
    if robot.mj_nq < 0:
        raise StateError(f"{robot.source} was not loaded from MJCF; no MuJoCo layout is known")
    qa = _finite_vector(q, robot.model.nq, "q")
    va = _finite_vector(v, robot.model.nv, "v")
    qpos = np.zeros(robot.mj_nq)
    qvel = np.zeros(robot.mj_nv)
    if robot.floating:
        qpos[0:7], qvel[0:6] = free_flyer_to_mujoco(qa[0:7], va[0:6])
    for j in robot.joints:
        qpos[j.mj_qpos] = qa[j.idx_q]
        qvel[j.mj_dof] = va[j.idx_v]
    return qpos, qvel


def state_from_joint_state(
    robot: Robot,
    names: Sequence[str],
    positions: ArrayLike,
    velocities: ArrayLike | None,
    base_position: ArrayLike = (0.0, 0.0, 0.0),
    base_orientation_xyzw: ArrayLike = (0.0, 0.0, 0.0, 1.0),
    base_linear_velocity: ArrayLike = (0.0, 0.0, 0.0),
    base_angular_velocity: ArrayLike = (0.0, 0.0, 0.0),
    *,
    twist_frame: Literal["local", "world"] = "local",
    allow_missing: bool = False,
) -> RobotState:
    """A named joint state (sensor_msgs/JointState layout) plus base pose/twist → (q, v).

    Args:
        names: joint names; every model joint must appear (unless ``allow_missing``, which keeps
            0 for absent joints), none may be unknown or repeated.
        positions: rad or m, same length as ``names``.
        velocities: rad/s or m/s, same length as ``names`` (``None`` → zeros).
        base_position: root position in the world frame, m.
        base_orientation_xyzw: root orientation (ROS order x, y, z, w).
        base_linear_velocity, base_angular_velocity: root twist, m/s and rad/s, expressed in the
            root (``"local"``, nav_msgs/Odometry convention) or ``"world"`` frame.

    Raises:
        StateError: unknown/missing/duplicate names, wrong lengths, NaN/inf.
    """
    n = len(names)
    pos = _finite_vector(positions, n, "joint positions")
    vel = np.zeros(n) if velocities is None else _finite_vector(velocities, n, "joint velocities")
    if len(set(names)) != n:
        dup = sorted({x for x in names if list(names).count(x) > 1})
        raise StateError(f"joint names must be unique; repeated: {dup}")
    known = {j.name: j for j in robot.joints}
    unknown = [x for x in names if x not in known]
    if unknown:
        raise StateError(
            f"joints {unknown} are not in the model; known joints: {list(robot.joint_names)}"
        )
    missing = [x for x in robot.joint_names if x not in set(names)]
    if missing and not allow_missing:
        raise StateError(f"joint state lacks model joints {missing}")
    q = np.asarray(pin.neutral(robot.model), dtype=float).copy()
    v = np.zeros(robot.model.nv)
    if robot.floating:
        quat = _unit_quaternion(base_orientation_xyzw, "base orientation (x, y, z, w)")
        lin = _finite_vector(base_linear_velocity, 3, "base linear velocity")
        ang = _finite_vector(base_angular_velocity, 3, "base angular velocity")
        q[0:3] = _finite_vector(base_position, 3, "base position")
        q[3:7] = quat
        if twist_frame == "world":
            R = _rotation_xyzw(quat)
            lin, ang = R.T @ lin, R.T @ ang
        elif twist_frame != "local":
            raise StateError(f'twist_frame must be "local" or "world"; got "{twist_frame}"')
        v[0:3], v[3:6] = lin, ang
    for name, x, xd in zip(names, pos, vel, strict=True):
        j = known[name]
        if j.unbounded:
            q[j.idx_q], q[j.idx_q + 1] = math.cos(x), math.sin(x)
        else:
            q[j.idx_q] = x
        v[j.idx_v] = xd
    return RobotState(q, v)

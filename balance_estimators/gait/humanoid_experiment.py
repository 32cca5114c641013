"""Thesis sections 4.2–4.3 on the bundled humanoid: COM- against SFPE-based momentum reference.

The experiment. The humanoid stands in single support on its left foot at rest (keyframe
``single_support_left``: COM over the left sole centre, right sole lifted 0.08 m), the upper
body (waist, neck, arms) held static as in the thesis. At t = 0 the pelvis receives an
instantaneous velocity disturbance Δv along +x. Each control tick the estimator suite
(`suite.BalanceEstimator`) evaluates ICP, DCM, 3D FPE, GFPE and SFPE on the true state, and a
desired COM velocity is formed from one of two momentum references (Fig. 4.6):

    (a) COM-based:   v̄_C = K (Ḡ − G),     Ḡ = stance sole centre, G = COM ground projection;
    (b) SFPE-based:  v̄_C = K (S̄ − S),     S̄ = stance sole centre, S = SFPE point (eq. 4.14);

K = 5 s⁻¹ (thesis), l̄_C = m v̄_C. With ``stepping`` on, a step is taken when the SFPE flags
``step_needed`` with Ŝ outside the support polygon on ``step_persistence`` consecutive ticks
(Fig. 4.8b): the raised foot swings (quintic pose splines) to land its sole centre at Ŝ_x
(at most ``max_step_length`` ahead of the stance sole centre), keeping its lateral offset.

Where this departs from the thesis (Atlas in Drake, torque-controlled by the CMM QP of its
ref. [112], which tracks l̄_C with PD gains on the momentum error). The humanoid here is
position-servoed (PD + static feed-forward, `sim_bridge`), so the momentum reference cannot
be a QP cost. Instead the COM velocity

    v_cmd = v̄_C + D (v̄_C − v_C),    D = ``damping`` (0.5),

is the feed-forward velocity of the horizontal COM task of the prioritized IK
(`control.whole_body_ik`: stance foot at level 1, COM + pelvis orientation at level 2, the
COM height at level 2 in single support and 3 in double support, posture at level 3), with
zero position error, so the IK moves the joint reference to give the COM the velocity v_cmd.
The D term is the "damping on the COM velocity" of section 4.2, the kinematic counterpart of
the QP's PD on the momentum error: without it (D = 0) the COM-based loop on this robot let a
lateral oscillation grow until it fell sideways 2–3 s after a 0.3 m/s sagittal disturbance.
The COM height is held at its initial value. The upper body is held static by locking it out
of the IK model (`pin.buildReducedModel` at the keyframe angles) and servoing it to the
keyframe. The pelvis disturbance is applied so that the stance sole stays at rest: the
stance-leg joint velocities are set to cancel the sole velocity the base twist would give it
(Δv applied to the free joint alone would move the planted foot too, which MuJoCo's contact
then stops through an impulse); the raised foot moves with the pelvis. During a swing the
COM height target is lowered by ``step_com_drop`` so the swing leg reaches. After a touchdown the
target point becomes the midpoint of the two sole centres and the reference the COM-based one
(the SFPE's single-support anchor model does not describe the double-support phase).

A fall is declared when the COM drops below ``fall_height_ratio`` of its initial height or a
body other than a foot touches the ground; a run survives when it does not fall within
``duration``.
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_estimators.control.feedforward import static_torques
from balance_estimators.control.momentum_qp import FrameTarget, MomentumQP, QpParameters, QpTargets
from balance_estimators.control.whole_body_ik import IkParameters, IkTargets, WholeBodyIK
from balance_estimators.errors import ConfigError
from balance_estimators.gait.spline import PoseSample, PoseSpline
from balance_estimators.gait.state_machine import FootGeometry
from balance_estimators.robot import (
    JointIndex,
    Robot,
    load_robot,
    mujoco_to_pinocchio,
    pinocchio_to_mujoco,
)
from balance_estimators.suite import BalanceEstimateResult, BalanceEstimator, EstimatorConfig
from balance_estimators.support_polygon import SupportPolygon, sole_points_from_mjcf

__all__ = [
    "ESTIMATORS",
    "EstimatorEvents",
    "ExperimentConfig",
    "ExperimentRun",
    "MomentumReference",
    "Phase",
    "desired_com_velocity",
    "first_persistent",
    "run_disturbance",
    "upper_body_locked_robot",
]

FloatArray = NDArray[np.float64]
MomentumReference = Literal["com", "sfpe"]
Phase = Literal["single", "swing", "double"]
ESTIMATORS = ("icp", "dcm", "fpe3d", "gfpe", "sfpe")
_LEG_WORDS = ("hip", "knee", "ankle")


@dataclass(frozen=True)
class ExperimentConfig:
    """Parameters of one run (SI units).

    Attributes:
        model: bundled model name or MJCF path (a humanoid with the joint names of
            ``sim_bridge/models/humanoid.xml``).
        keyframe: single-support keyframe; the stance foot is the one in contact.
        reference: momentum reference, "com" (Fig. 4.6a) or "sfpe" (Fig. 4.6b).
        stepping: take an SFPE-based step when the SFPE persistently flags one (Fig. 4.8b).
        gain: K of v̄_C = K·(target − point) [1/s] (thesis: 5).
        max_com_speed: bound on |v̄_C| [m/s]. The CMM QP of the thesis cannot ask for more
            than the contacts give; this kinematic loop can: with 1.5 m/s the SFPE reference
            after Δv = 0.6 m/s unloaded the stance foot (normal force 0 N after 17 ms, a hop),
            with 0.5 m/s the normal force stayed above 220 N (weight 601 N).
        duration: simulated time after the disturbance [s].
        control_period: controller period [s], a multiple of the physics step.
        step_persistence: consecutive ticks of SFPE step_needed (outside the SP) that
            trigger a step [-].
        swing_duration: time from the step trigger to touchdown [s].
        swing_clearance: sole height at the end of the forward part of the swing [m].
        max_step_length: bound on the landing sole centre's x − stance sole centre's x [m]:
            with the hip 0.69 m above the ankle at touchdown the leg reaches ≈ 0.2 m ahead of
            the hip; 0.35 m put the knee at its limit and the IK bent the stance knee instead.
        touchdown_depth: the landing target sits this far below the ground plane [m], so
            the sole reaches the ground even if the swing lags.
        fall_height_ratio: COM height fraction below which the robot has fallen [-].
        stop_on_fall: end the run at the fall.
        ik: IK parameter overrides (flat names of `IkParameters`, except ``dt``).
        step_com_drop: the COM height target is lowered by this much over the swing [m], so
            that the swing leg (0.72 m hip–ankle at full stretch) reaches the landing point.
        damping: D of the commanded COM velocity (1 + D) v̄_C − D v_C [-], the damping on
            the COM velocity of section 4.2 (see the module docstring).
        controller: "ik" (the kinematic loop above) or "qp": the momentum reference as the
            cost of a torque-level QP, as in the thesis (`control/momentum_qp.py` on the full
            robot: l̇ = m k_d (v̄_C − v_C) with the COP inside the stance sole, the IK's joint
            reference and the keyframe upper body as its posture task, joint torques sent as
            feed-forward with the servos following the predicted motion); ``damping`` is then
            not used (k_d is the PD on the momentum error).
        qp: QpParameters overrides (except ``dt``).
    """

    model: str = "humanoid"
    keyframe: str = "single_support_left"
    reference: MomentumReference = "com"
    stepping: bool = False
    gain: float = 5.0
    max_com_speed: float = 0.5
    duration: float = 3.0
    control_period: float = 0.005
    step_persistence: int = 5
    swing_duration: float = 0.35
    swing_clearance: float = 0.03
    max_step_length: float = 0.25
    touchdown_depth: float = 0.01
    fall_height_ratio: float = 0.7
    stop_on_fall: bool = True
    ik: tuple[tuple[str, Any], ...] = ()
    damping: float = 0.5
    step_com_drop: float = 0.1
    controller: str = "ik"
    qp: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.reference not in ("com", "sfpe"):
            raise ConfigError(f'reference must be "com" or "sfpe"; got "{self.reference}"')
        for name in ("gain", "max_com_speed", "duration", "control_period", "swing_duration"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"{name} must be > 0; got {getattr(self, name)}")
        if not self.step_com_drop >= 0.0:
            raise ConfigError(f"step_com_drop must be ≥ 0 m; got {self.step_com_drop}")
        if not self.damping >= 0.0:
            raise ConfigError(f"damping must be ≥ 0; got {self.damping}")
        if self.step_persistence < 1:
            raise ConfigError(f"step_persistence must be ≥ 1 tick; got {self.step_persistence}")
        if any(k == "dt" for k, _ in self.ik) or any(k == "dt" for k, _ in self.qp):
            raise ConfigError("ik and qp must not set dt; it is the control_period")
        if self.controller not in ("ik", "qp"):
            raise ConfigError(f'controller must be "ik" or "qp"; got "{self.controller}"')


@dataclass(frozen=True)
class EstimatorEvents:
    """When one balance point signalled trouble in one run.

    Attributes:
        name: estimator name.
        first_outside: first time [s] the point lay outside the support polygon, or None.
        first_step_needed: first time [s] the estimator flagged step_needed, or None.
        first_persistent_step: first time [s] the point had been outside the polygon with
            step_needed for ``step_persistence`` consecutive ticks (for the SFPE: the step
            trigger), or None.
        fraction_outside: share of the ticks with the point outside the polygon [-].
        outside_at_end: outside the polygon at the last tick.
    """

    name: str
    first_outside: float | None
    first_step_needed: float | None
    first_persistent_step: float | None
    fraction_outside: float
    outside_at_end: bool


@dataclass(frozen=True)
class ExperimentRun:
    """Time series (control rate) and outcome of one disturbance.

    Attributes:
        config: what was run.
        disturbance: pelvis Δv along +x [m/s].
        com_velocity0: COM velocity just after the disturbance [m/s] (3,).
        mass: total mass [kg].
        time: (n,) [s] since the disturbance.
        com, com_velocity: (n, 3) [m, m/s].
        momentum: (n, 3) measured linear momentum l_C = m v_C [kg·m/s].
        momentum_reference: (n, 3) l̄_C = m v̄_C [kg·m/s] (z: 0).
        cop: (n, 3) measured COP [m].
        points: balance point by name, (n, 3) [m].
        outside: by name, (n,) whether the point lies outside the support polygon.
        step_needed: by name, (n,) the estimator's step_needed flag.
        phase: per tick, "single", "swing" or "double".
        ik_status: (n,) `IkStatus` flags of the IK solve.
        stance_sole: (4, 3) stance sole corners at t = 0 [m].
        stance_ankle: stance ankle (foot frame origin) at t = 0 [m] (3,).
        swing_sole: (4, 3) swing sole corners at touchdown [m], or None.
        swing_ankle: swing ankle at touchdown [m] (3,), or None.
        step_target: landing target of the swing sole centre [m] (3,), or None.
        step_time: step trigger time [s], or None.
        touchdown_time: touchdown time [s], or None.
        events: per estimator.
        survived: no fall within the duration.
        fell_at: fall time [s] or None.
        final_com_speed: |v_C| at the last tick [m/s].
        wall_time: [s].
    """

    config: ExperimentConfig
    disturbance: float
    com_velocity0: FloatArray
    mass: float
    time: FloatArray
    com: FloatArray
    com_velocity: FloatArray
    momentum: FloatArray
    momentum_reference: FloatArray
    cop: FloatArray
    points: dict[str, FloatArray]
    outside: dict[str, NDArray[np.bool_]]
    step_needed: dict[str, NDArray[np.bool_]]
    phase: tuple[str, ...]
    ik_status: NDArray[np.int64]
    stance_sole: FloatArray
    stance_ankle: FloatArray
    swing_sole: FloatArray | None
    swing_ankle: FloatArray | None
    step_target: FloatArray | None
    step_time: float | None
    touchdown_time: float | None
    events: dict[str, EstimatorEvents]
    survived: bool
    fell_at: float | None
    final_com_speed: float
    wall_time: float

    @property
    def stepped(self) -> bool:
        """A step was taken (the swing foot touched down)."""
        return self.touchdown_time is not None

    @property
    def recovered(self) -> bool:
        """Survived and the COM nearly at rest at the end (|v_C| < 0.05 m/s)."""
        return self.survived and self.final_com_speed < 0.05


def desired_com_velocity(
    reference: MomentumReference,
    target: FloatArray,
    estimate: BalanceEstimateResult,
    gain: float,
    max_speed: float,
) -> FloatArray:
    """Desired horizontal COM velocity v̄_C [m/s] (3,), z = 0 (Fig. 4.6).

    COM-based: v̄_C = K (Ḡ − G); SFPE-based: v̄_C = K (S̄ − S) (section 4.3), with the
    target point Ḡ = S̄ = ``target``; clipped to ``max_speed``. An invalid SFPE gives zero.
    """
    if reference == "sfpe":
        point = np.asarray(estimate.sfpe.point, dtype=float) if estimate.sfpe.valid else None
    else:
        point = np.asarray(estimate.cog, dtype=float)
    v = np.zeros(3)
    if point is None:
        return v
    v[:2] = gain * (np.asarray(target, dtype=float)[:2] - point[:2])
    speed = float(np.hypot(v[0], v[1]))
    if speed > max_speed:
        v[:2] *= max_speed / speed
    return v


def first_persistent(flags: NDArray[np.bool_], ticks: int) -> int | None:
    """Index of the tick at which ``flags`` has been True for ``ticks`` consecutive ticks."""
    run = 0
    for k, f in enumerate(flags):
        run = run + 1 if f else 0
        if run >= ticks:
            return k
    return None


def upper_body_locked_robot(robot: Robot, q_lock: FloatArray) -> Robot:
    """The robot with every joint except the legs' locked at ``q_lock`` (Pinocchio q).

    The locked bodies' inertia is merged into their parents (``pin.buildReducedModel``), so
    mass, COM and the feet frames are those of the full robot held in that posture.
    """
    locked = [j.name for j in robot.joints if not any(w in j.name for w in _LEG_WORDS)]
    ids = [robot.model.getJointId(n) for n in locked]
    reduced = pin.buildReducedModel(robot.model, ids, np.asarray(q_lock, dtype=float))
    joints = []
    for j in robot.joints:
        if j.name in locked:
            continue
        jm = reduced.joints[reduced.getJointId(j.name)]
        joints.append(JointIndex(j.name, int(jm.idx_q), int(jm.idx_v)))
    return Robot(
        model=reduced,
        name=f"{robot.name}_legs",
        joints=tuple(joints),
        root_body=robot.root_body,
        floating=True,
        mass=float(pin.computeTotalMass(reduced)),
        source=robot.source,
    )


def _corners(robot: Robot, data: pin.Data, frame: str, geometry: FootGeometry) -> FloatArray:
    M = data.oMf[robot.frame_id(frame)]
    return np.asarray(M.translation + geometry.corners_local @ M.rotation.T, dtype=float)


def _disturb(
    sim: Any, robot: Robot, stance_frame: str, stance_joints: Sequence[str], dv: float
) -> None:
    """Give the pelvis a world +x velocity dv [m/s] with the stance sole kept at rest."""
    st = mujoco_to_pinocchio(robot, sim.data.qpos, np.zeros(robot.mj_nv))
    model, data = robot.model, robot.create_data()
    R = pin.Quaternion(st.q[6], st.q[3], st.q[4], st.q[5]).toRotationMatrix()
    v = np.zeros(model.nv)
    v[0:3] = R.T @ np.array([dv, 0.0, 0.0])
    pin.computeJointJacobians(model, data, st.q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, robot.frame_id(stance_frame), pin.ReferenceFrame.LOCAL)
    cols = [robot.joint(n).idx_v for n in stance_joints]
    v[cols] = np.linalg.lstsq(J[:, cols], -J[:, :6] @ v[:6], rcond=None)[0]
    _, qvel = pinocchio_to_mujoco(robot, st.q, v)
    sim.data.qvel[:] = qvel
    sim.forward()


@dataclass
class _Swing:
    """Swing plan of the raised foot: forward part then the drop (mutable, internal)."""

    forward: PoseSpline
    drop: PoseSpline
    target: FloatArray
    trigger: float
    switch: float = field(init=False)

    def __post_init__(self) -> None:
        self.switch = self.forward.end_time

    def sample(self, t: float) -> PoseSample:
        return self.forward.sample(t) if t < self.switch else self.drop.sample(t)


def run_disturbance(
    dv: float, config: ExperimentConfig | None = None, sim: Any = None
) -> ExperimentRun:
    """Simulate one pelvis disturbance Δv = ``dv`` [m/s] along +x (see the module docstring).

    Args:
        dv: disturbance [m/s] (≥ 0).
        config: run parameters.
        sim: an existing `sim_bridge.Simulation` of the same model to reuse (it is reset).

    Raises:
        ConfigError: dv negative or not finite, or the keyframe is not in single support.
    """
    from sim_bridge.sim import Simulation

    cfg = config or ExperimentConfig()
    if not (np.isfinite(dv) and dv >= 0.0):
        raise ConfigError(f"the disturbance must be a finite Δv ≥ 0 m/s; got {dv!r}")
    t_wall = _time.perf_counter()
    if sim is None:
        sim = Simulation(cfg.model, keyframe=cfg.keyframe, viewer=False)
    else:
        sim.reset(cfg.keyframe)
    robot = load_robot(sim.path)
    contacts = sim.contacts()
    flags = (bool(contacts.in_contact[0]), bool(contacts.in_contact[1]))
    if flags not in ((True, False), (False, True)):
        raise ConfigError(
            f'keyframe "{cfg.keyframe}" must start in single support; contacts (left, right) '
            f"= {flags}"
        )
    stance, swing = ("left", "right") if flags[0] else ("right", "left")
    stance_frame, swing_frame = f"{stance}_foot", f"{swing}_foot"
    geometry = {
        f: FootGeometry(np.asarray(sole_points_from_mjcf(sim.path, f), dtype=float))
        for f in (stance_frame, swing_frame)
    }
    st0 = mujoco_to_pinocchio(robot, sim.data.qpos, sim.data.qvel)
    legs = upper_body_locked_robot(robot, st0.q)
    leg_names = legs.joint_names
    every = max(1, round(cfg.control_period / sim.timestep))
    dt = every * sim.timestep
    ik = WholeBodyIK(
        legs,
        IkParameters(dt=dt, **dict(cfg.ik)),
        left_frame="left_foot",
        right_frame="right_foot",
    )
    suite = BalanceEstimator(robot, EstimatorConfig(angular_momentum="measured"))
    wbc: MomentumQP | None = None
    if cfg.controller == "qp":
        wbc = MomentumQP(
            robot,
            {robot.frame_id(f): geometry[f].corners_local for f in (stance_frame, swing_frame)},
            QpParameters(dt=dt, **dict(cfg.qp)),
            root_frame=robot.root_body,
        )
    full_data, ff_data, leg_data = robot.create_data(), robot.create_data(), legs.create_data()
    idx_full_q = np.array([robot.joint(n).idx_q for n in leg_names])
    idx_full_v = np.array([robot.joint(n).idx_v for n in robot.joint_names])
    idx_leg_q = np.array([legs.joint(n).idx_q for n in leg_names])
    q_hold = st0.q.copy()
    leg_in_names = np.array(
        [names_index for names_index, n in enumerate(robot.joint_names) if n in leg_names]
    )
    leg_order = [robot.joint_names[k] for k in leg_in_names]
    if leg_order != list(leg_names):
        raise ConfigError(f"leg joints {leg_order} are not in the IK model's order {leg_names}")

    def to_legs(q: FloatArray) -> FloatArray:
        out = np.zeros(legs.model.nq)
        out[:7] = q[:7]
        out[idx_leg_q] = q[idx_full_q]
        return out

    pin.framesForwardKinematics(robot.model, full_data, st0.q)
    stance_sole = _corners(robot, full_data, stance_frame, geometry[stance_frame])
    target = stance_sole.mean(axis=0)
    stance_ankle = np.asarray(full_data.oMf[robot.frame_id(stance_frame)].translation).copy()
    pose = {
        f: PoseSample.at_rest(
            full_data.oMf[robot.frame_id(f)].translation, full_data.oMf[robot.frame_id(f)].rotation
        )
        for f in (stance_frame, swing_frame)
    }
    pelvis_rotation = np.asarray(full_data.oMf[robot.frame_id(robot.root_body)].rotation).copy()
    com_height = float(pin.centerOfMass(robot.model, full_data, st0.q)[2])
    ik.reset(to_legs(st0.q))

    stance_joints = [n for n in robot.joint_names if n.startswith(stance) and n in leg_names]
    _disturb(sim, robot, stance_frame, stance_joints, dv)
    com_velocity0 = sim.center_of_mass()[1].copy()

    mass = robot.mass
    names = robot.joint_names
    rows: dict[str, list[Any]] = {
        k: [] for k in ("t", "com", "vcom", "lref", "cop", "phase", "ik", *ESTIMATORS)
    }
    out_rows: dict[str, list[bool]] = {k: [] for k in ESTIMATORS}
    need_rows: dict[str, list[bool]] = {k: [] for k in ESTIMATORS}
    swing_plan: _Swing | None = None
    phase: Phase = "single"
    touchdown: float | None = None
    swing_sole: FloatArray | None = None
    swing_ankle: FloatArray | None = None
    sfpe_run = 0
    fell_at: float | None = None
    n_ticks = max(1, round(cfg.duration / dt))
    for _ in range(n_ticks):
        t = sim.time
        st = mujoco_to_pinocchio(robot, sim.data.qpos, sim.data.qvel)
        c = sim.contacts()
        feet_in = (bool(c.in_contact[0]), bool(c.in_contact[1]))
        cop = c.cop if any(feet_in) else None
        est = suite.estimate(st.q, st.v, feet_in, cop)
        polygon = SupportPolygon(np.asarray(est.support_polygon, dtype=float))
        for name in ESTIMATORS:
            p = getattr(est, name)
            out_rows[name].append(bool(p.valid) and not polygon.contains(p.point, tol=1e-9))
            need_rows[name].append(bool(p.step_needed))
            rows[name].append(np.asarray(p.point, dtype=float))
        sfpe_out = out_rows["sfpe"][-1] and need_rows["sfpe"][-1]
        sfpe_run = sfpe_run + 1 if sfpe_out else 0

        pin.framesForwardKinematics(robot.model, full_data, st.q)
        if phase == "swing" and swing_plan is not None and t > swing_plan.trigger + 0.05:
            swing_in = feet_in[1] if swing == "right" else feet_in[0]
            if swing_in or t >= swing_plan.drop.end_time + 0.2:
                phase = "double"
                touchdown = t
                M = full_data.oMf[robot.frame_id(swing_frame)]
                pose[swing_frame] = PoseSample.at_rest(M.translation, M.rotation)
                swing_sole = _corners(robot, full_data, swing_frame, geometry[swing_frame])
                swing_ankle = np.asarray(M.translation).copy()
        if phase == "single" and cfg.stepping and sfpe_run >= cfg.step_persistence:
            swing_plan = _plan_swing(cfg, t, est, target, pose[swing_frame], geometry[swing_frame])
            phase = "swing"

        goal = target
        if phase == "double":
            goal = 0.5 * (
                _corners(robot, full_data, stance_frame, geometry[stance_frame]).mean(axis=0)
                + _corners(robot, full_data, swing_frame, geometry[swing_frame]).mean(axis=0)
            )
        ref: MomentumReference = "com" if phase == "double" else cfg.reference
        v_bar = desired_com_velocity(ref, goal, est, cfg.gain, cfg.max_com_speed)
        q_legs = to_legs(st.q)
        v_cmd = v_bar.copy()
        v_cmd[:2] += cfg.damping * (v_bar[:2] - np.asarray(est.com_velocity)[:2])
        q_lin = ik.linearization_point(q_legs)
        c_ik = np.asarray(pin.centerOfMass(legs.model, leg_data, q_lin), dtype=float)
        height = com_height
        if phase != "single" and swing_plan is not None:
            ramp = min(1.0, (t - swing_plan.trigger) / cfg.swing_duration)
            height = com_height - ramp * cfg.step_com_drop
        com_target = np.array([c_ik[0], c_ik[1], height])
        feet_targets = {
            stance_frame: pose[stance_frame],
            swing_frame: swing_plan.sample(t)
            if phase == "swing" and swing_plan is not None
            else pose[swing_frame],
        }
        support = (True, True) if phase == "double" else (stance == "left", stance == "right")
        L, Rt = feet_targets["left_foot"], feet_targets["right_foot"]
        res = ik.solve(
            q_legs,
            IkTargets(
                left_position=L.position,
                left_rotation=L.rotation,
                right_position=Rt.position,
                right_rotation=Rt.rotation,
                com_position=com_target,
                com_velocity=v_cmd,
                left_velocity=np.concatenate([L.linear_velocity, L.angular_velocity]),
                right_velocity=np.concatenate([Rt.linear_velocity, Rt.angular_velocity]),
                pelvis_rotation=pelvis_rotation,
                support=support,
                com_height_priority=3 if phase == "double" else 2,
            ),
        )
        q_cmd = q_hold.copy()
        q_cmd[:7] = st.q[:7]
        q_cmd[idx_full_q] = res.positions
        qd_cmd = np.zeros(len(names))
        qd_cmd[leg_in_names] = res.velocities
        frames = [robot.frame_id(stance_frame)]
        if phase == "double":
            frames.append(robot.frame_id(swing_frame))
        joint_q = q_cmd[[robot.joint(n).idx_q for n in names]]
        if wbc is not None:
            qp_res = wbc.solve(
                st.q,
                st.v,
                QpTargets(
                    com_position=np.array([est.com[0], est.com[1], height]),
                    com_velocity=v_bar,
                    pelvis_rotation=pelvis_rotation,
                    support=tuple(frames),
                    moving=()
                    if phase == "double"
                    else (
                        FrameTarget.from_pose(
                            robot.frame_id(swing_frame), feet_targets[swing_frame]
                        ),
                    ),
                    posture=joint_q,
                    posture_velocity=qd_cmd,
                ),
            )
            sim.set_command(qp_res.positions, names, qp_res.velocities, qp_res.torques)
        else:
            tau = static_torques(robot.model, ff_data, q_cmd, frames, None, idx_full_v)
            sim.set_command(joint_q, names, qd_cmd, tau)

        vcom = np.asarray(est.com_velocity, dtype=float)
        rows["t"].append(t)
        rows["com"].append(np.asarray(est.com, dtype=float))
        rows["vcom"].append(vcom)
        rows["lref"].append(mass * v_bar)
        rows["cop"].append(np.asarray(c.cop, dtype=float))
        rows["phase"].append(phase)
        rows["ik"].append(int(res.status))
        if (
            est.com[2] < cfg.fall_height_ratio * com_height
            or float(np.linalg.norm(c.other_force)) > 1.0
        ):
            fell_at = t
            if cfg.stop_on_fall:
                break
        sim.step(every)

    time_s = np.asarray(rows["t"], dtype=float)
    outside = {k: np.asarray(v, dtype=bool) for k, v in out_rows.items()}
    needed = {k: np.asarray(v, dtype=bool) for k, v in need_rows.items()}
    events = {
        k: _events(k, time_s, outside[k], needed[k], cfg.step_persistence) for k in ESTIMATORS
    }
    vcom_all = np.asarray(rows["vcom"], dtype=float)
    return ExperimentRun(
        config=cfg,
        disturbance=float(dv),
        com_velocity0=np.asarray(com_velocity0, dtype=float),
        mass=mass,
        time=time_s,
        com=np.asarray(rows["com"], dtype=float),
        com_velocity=vcom_all,
        momentum=mass * vcom_all,
        momentum_reference=np.asarray(rows["lref"], dtype=float),
        cop=np.asarray(rows["cop"], dtype=float),
        points={k: np.asarray(rows[k], dtype=float) for k in ESTIMATORS},
        outside=outside,
        step_needed=needed,
        phase=tuple(rows["phase"]),
        ik_status=np.asarray(rows["ik"], dtype=np.int64),
        stance_sole=stance_sole,
        stance_ankle=stance_ankle,
        swing_sole=swing_sole,
        swing_ankle=swing_ankle,
        step_target=None if swing_plan is None else swing_plan.target,
        step_time=None if swing_plan is None else swing_plan.trigger,
        touchdown_time=touchdown,
        events=events,
        survived=fell_at is None,
        fell_at=fell_at,
        final_com_speed=float(np.linalg.norm(vcom_all[-1])),
        wall_time=_time.perf_counter() - t_wall,
    )


def _plan_swing(
    cfg: ExperimentConfig,
    t: float,
    est: BalanceEstimateResult,
    stance_centre: FloatArray,
    start: PoseSample,
    geometry: FootGeometry,
) -> _Swing:
    """Swing to land the sole centre at (Ŝ_x, current sole y) (clipped), flat."""
    R = start.rotation
    sole_now = start.position + R @ geometry.centre_local
    x = float(np.clip(est.sfpe.point[0], stance_centre[0], stance_centre[0] + cfg.max_step_length))
    land = np.array([x, sole_now[1], -cfg.touchdown_depth])
    above = np.array([x, sole_now[1], cfg.swing_clearance])
    t_fwd = 0.7 * cfg.swing_duration
    forward = PoseSpline.between(
        start, geometry.body_position_for(above, R), R, t_fwd, start_time=t
    )
    mid = forward.sample(t + t_fwd)
    drop = PoseSpline.between(
        mid,
        geometry.body_position_for(land, R),
        R,
        cfg.swing_duration - t_fwd,
        start_time=t + t_fwd,
    )
    return _Swing(forward=forward, drop=drop, target=np.array([x, sole_now[1], 0.0]), trigger=t)


def _events(
    name: str,
    t: FloatArray,
    outside: NDArray[np.bool_],
    needed: NDArray[np.bool_],
    persistence: int,
) -> EstimatorEvents:
    def first(flags: NDArray[np.bool_]) -> float | None:
        idx = np.flatnonzero(flags)
        return float(t[idx[0]]) if len(idx) else None

    k = first_persistent(needed & outside, persistence)
    return EstimatorEvents(
        name=name,
        first_outside=first(outside),
        first_step_needed=first(needed),
        first_persistent_step=None if k is None else float(t[k]),
        fraction_outside=float(np.mean(outside)) if len(outside) else 0.0,
        outside_at_end=bool(outside[-1]) if len(outside) else False,
    )


def with_reference(
    config: ExperimentConfig, reference: MomentumReference, stepping: bool
) -> ExperimentConfig:
    """``config`` with another momentum reference and stepping switch."""
    return replace(config, reference=reference, stepping=stepping)


__all__ += ["with_reference"]


def largest_survived(runs: Sequence[ExperimentRun]) -> float | None:
    """Largest Δv [m/s] such that every run up to it (in increasing Δv) survived, or None.

    ``runs`` are runs of one controller; a survival above a fall does not count (the
    threshold is the end of the first unbroken run of survivals from the smallest Δv).
    """
    best: float | None = None
    for r in sorted(runs, key=lambda r: r.disturbance):
        if not r.survived:
            break
        best = r.disturbance
    return best


__all__ += ["largest_survived"]

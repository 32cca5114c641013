"""Prioritized differential inverse kinematics on the floating-base model (thesis section 3.2).

"In each state, task trajectories are prioritized into high and low categories. […] The
overall Jacobian is found by projecting the low-priority Jacobian onto the null space of the
high-priority Jacobian, and this overall Jacobian is inverted" (section 3.2, after [60]).
Each task i is a velocity request ẋ_i = ẋ_i^ff + K_i·e_i with Jacobian J_i (nv columns,
free-flyer first). For levels 1…n (stacked tasks of equal priority):

    δv_1 = J_1^# ẋ_1,                            N_1 = I − J_1^+ J_1,
    δv_k = δv_{k−1} + (J_k N_{k−1})^# (ẋ_k − J_k δv_{k−1}),
    N_k  = N_{k−1} − (J_k N_{k−1})^+ (J_k N_{k−1}),                               (IK)

with J^# = Jᵀ(JJᵀ + λ²I)⁻¹ the damped pseudo-inverse and J^+ the exact (truncated-SVD) one,
so a lower level never changes what a higher one achieves: J_1 N_1 = 0 exactly.

Levels used here: 1 = both feet (6-D pose each), 2 = horizontal COM and pelvis orientation,
3 = COM height and joint posture (``com_height_priority=2`` moves the height up to level 2).
The height yields first: after a long step the legs cannot reach the Stand height, and a
height task above the feet' null space would pull the rear foot off the ground.

In single support (a foot flagged in ``IkTargets.swing``) with ``swing_foot_priority=3``
(default) the levels are 1 = stance foot, 2 = 3-D COM and pelvis without the swing leg's
joint columns, 3 = swing foot, 4 = posture: "stance leg for the body, swing leg for the
foot". With the swing foot at level 1 the base was a free variable of the foot task: a
stretched trailing leg cannot shorten, so its lift was solved by raising the base, i.e. by
extending the stance knee (walking at 0.15 m/s: COM up to 0.451 m from a 0.418 m Stand
height, both feet off the ground). Measured on the biped, defaults otherwise: walking at
0.125–0.3 m/s the COM stays within 1 mm of its Stand height until 0.3 s before a fall (level
1: up to 0.46 m); with 3 cm lift height 0.15 m/s survives 6.6 s / 11 steps (level 1:
3.2 s / 4 steps) and the mean time to fall over 19 commanded speeds in 0.08–0.3 m/s is
3.4 s (level 1 with 5 cm lift: 2.7 s; 0.13 m/s walks the whole 10 s); the push grid
(8 directions × 9–13 N·s at t = 0.5 s) 23/40 survived (level 1: 18/40); forward pushes of
10–13 N·s were recovered with one step (9 N·s: two, the first one overshot).
Variants measured and dropped: the height at level 3 (the hop stayed: COM to 0.472 m);
the swing leg not masked out of level 2 (0.15 m/s walked 12 s, but every forward push of
9–13 N·s fell); measured base velocity fed forward into the swing-foot task (internal
swing foot on target, push grid 18/40).

Closing the loop on a PD-servoed robot. The IK linearises at q_ik = (measured floating base,
internal joint reference q_ref). The joint part of δv is integrated into q_ref (clamped to
joint and velocity limits, and to within ``max_reference_deviation`` of the measured joints)
and sent to the servos as position/velocity targets, with static feed-forward torques
(`feedforward.py`); the base part is not commanded — the real base moves because the stance
feet hold the ground, and base velocity is made expensive (``base_weight``) so that tasks are
met by joint motion. The feet that carry load (``IkTargets.support``) take their pose error
from the measured robot, all other tasks from q_ik. Why this split, measured in MuJoCo on the
biped (pushes of 9–13 N·s, walking at 0.15 m/s):

* "measured" (linearise and integrate at the measured joints): the servo offset that holds
  the weight is erased every tick; leaning still absorbed 6 N·s, but no recovery step at
  9–12 N·s kept the robot up.
* "internal" with all errors on q_ik: servo lag makes a sole that lies flat on the ground look
  displaced; correcting that phantom error through the measured base kicked the stance knee
  straight at lift-off (the robot hopped off its stance foot).
* "hybrid" (errors and Jacobians at the measured q, command integrated from q_ref): fell at
  the first step (the swing-foot lag is integrated as if it were a task error).

Failures never leak: NaN/inf in the inputs or the solution returns the last good command with
``IkStatus.INVALID_INPUT``; saturations are reported as flags.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from enum import IntFlag
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ConfigError, require_finite_fields
from balance_estimators.robot import Robot

__all__ = [
    "IkParameters",
    "IkResult",
    "IkStatus",
    "IkTargets",
    "WholeBodyIK",
    "damped_pinv",
    "prioritized_solve",
]

FloatArray = NDArray[np.float64]


class IkStatus(IntFlag):
    """Diagnostics of one IK solve (flags combine)."""

    OK = 0
    JOINT_LIMIT = 1  # a joint reference was clamped at its position limit
    VELOCITY_LIMIT = 2  # the joint velocity was scaled down to the velocity limit
    INFEASIBLE = 4  # the high-priority (feet) residual exceeded feet_residual_tolerance
    INVALID_INPUT = 8  # NaN/inf in the state, targets or solution: last good command held
    DEVIATION_LIMIT = 16  # q_ref was pulled back towards the measured joints


@dataclass(frozen=True)
class IkParameters:
    """Gains and limits of the IK (SI units).

    Attributes:
        dt: integration step = control period [s].
        damping: λ of the damped pseudo-inverse [-].
        rank_tolerance: relative singular-value cut-off for the null-space projectors.
        foot_gain, com_gain, pelvis_gain, posture_gain: task feedback gains K_i [1/s].
        posture_weight: scale of the posture level rows (regularisation) [-].
        max_joint_velocity: |q̇_ref| bound [rad/s] (model velocity limits if smaller).
        limit_margin: stay this far inside the position limits [rad].
        max_reference_deviation: |q_ref − q_measured| bound per joint [rad].
        feet_residual_tolerance: feet task residual [m/s, rad/s] above which INFEASIBLE is set.
        linearize_at: "internal" (measured base + q_ref), "measured" (measured q) or
            "hybrid" (linearise at measured q, integrate from q_ref); see the module docstring.
        com_height_priority: 2 = COM height with the horizontal COM (3-D COM task), 3 = with
            the posture (it yields first when a long step makes the height unreachable).
        base_weight: cost of floating-base velocity relative to joint velocity in the
            minimum-norm solution. The base part of δv is not commanded (the real base only
            moves through the legs), so with w_b = 1 a swing-foot lift is partly "solved" by
            raising the base and extending the stance leg, which makes the robot hop.
        swing_foot_priority: IK level of a foot flagged in ``IkTargets.swing``: 1 = with the
            stance foot; 3 = after the 3-D COM and the pelvis (level 2, which then may not
            use the swing leg's joints), so that the base motion follows from the stance leg
            alone and the swing foot is tracked by the swing leg alone: the stance knee can
            no longer be extended to lift the swing foot (the single-support hop).
    """

    dt: float = 0.005
    damping: float = 1e-2
    rank_tolerance: float = 1e-6
    foot_gain: float = 40.0
    com_gain: float = 15.0
    pelvis_gain: float = 10.0
    posture_gain: float = 2.0
    posture_weight: float = 0.1
    max_joint_velocity: float = 12.0
    limit_margin: float = 0.01
    max_reference_deviation: float = 0.35
    feet_residual_tolerance: float = 0.05
    linearize_at: str = "internal"
    com_height_priority: int = 3
    base_weight: float = 10.0
    swing_foot_priority: int = 3

    def __post_init__(self) -> None:
        if self.swing_foot_priority not in (1, 3):
            raise ConfigError(f"swing_foot_priority must be 1 or 3; got {self.swing_foot_priority}")
        if not self.base_weight > 0.0:
            raise ConfigError(f"base_weight must be > 0; got {self.base_weight}")
        if not self.dt > 0.0:
            raise ConfigError(f"IK dt must be > 0 s; got {self.dt}")
        if self.linearize_at not in ("internal", "measured", "hybrid"):
            raise ConfigError(
                'linearize_at must be "internal", "measured" or "hybrid"; '
                f'got "{self.linearize_at}"'
            )
        for name in ("damping", "foot_gain", "com_gain", "pelvis_gain", "posture_gain"):
            if not getattr(self, name) >= 0.0:
                raise ConfigError(f"{name} must be ≥ 0; got {getattr(self, name)}")
        require_finite_fields(self)  # every other float field

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> IkParameters:
        """Build from a flat mapping of field names (unknown keys are a ConfigError)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"unknown IK parameters {unknown}; known: {sorted(known)}")
        return cls(**dict(values))

    @classmethod
    def from_yaml(
        cls, path: str | Path, node: str = "tracking_node", ignore: Sequence[str] = ("robot_model",)
    ) -> IkParameters:
        """Read ``<node>: ros__parameters:`` of a ROS 2 parameter file (``ignore`` skipped)."""
        import yaml

        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
        try:
            values = dict(doc[node]["ros__parameters"])
        except (KeyError, TypeError):
            raise ConfigError(f'{path}: expected "{node}: ros__parameters:" at the top') from None
        for key in ignore:
            values.pop(key, None)
        return cls.from_mapping(values)


@dataclass(frozen=True)
class IkTargets:
    """World-frame task targets for one solve.

    Attributes:
        left_position, right_position: foot body origins [m].
        left_rotation, right_rotation: foot orientations (3×3).
        left_velocity, right_velocity: 6-D spatial velocity feed-forward (linear [m/s],
            angular [rad/s]), world-aligned.
        com_position [m], com_velocity [m/s].
        pelvis_rotation: pelvis orientation target (3×3).
        posture: joint posture target (robot.joint_names order) [rad], or None for the
            posture captured at reset.
        support: (left, right) feet carrying load. Their pose error is measured on the real
            robot (measured q) rather than on the linearisation point: with the internal
            reference, servo lag makes FK(measured base, q_ref) of a sole that really lies
            on the ground look displaced, and "correcting" that phantom error with the
            stance leg fed back through the base and made the stance leg kick straight.
        com_height_priority: override of IkParameters.com_height_priority for this solve.
        swing: (left, right) feet in the air; their task goes to
            IkParameters.swing_foot_priority.
    """

    left_position: FloatArray
    left_rotation: FloatArray
    right_position: FloatArray
    right_rotation: FloatArray
    com_position: FloatArray
    com_velocity: FloatArray = field(default_factory=lambda: np.zeros(3))
    left_velocity: FloatArray = field(default_factory=lambda: np.zeros(6))
    right_velocity: FloatArray = field(default_factory=lambda: np.zeros(6))
    pelvis_rotation: FloatArray = field(default_factory=lambda: np.eye(3))
    posture: FloatArray | None = None
    support: tuple[bool, bool] = (False, False)
    com_height_priority: int | None = None
    swing: tuple[bool, bool] = (False, False)

    def is_finite(self) -> bool:
        """True when every number in the targets is finite."""
        arrays = [
            self.left_position,
            self.left_rotation,
            self.right_position,
            self.right_rotation,
            self.com_position,
            self.com_velocity,
            self.left_velocity,
            self.right_velocity,
            self.pelvis_rotation,
        ]
        if self.posture is not None:
            arrays.append(self.posture)
        return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


@dataclass(frozen=True)
class IkResult:
    """Joint commands of one solve (robot.joint_names order).

    Attributes:
        positions: joint position targets q_ref [rad].
        velocities: joint velocity targets q̇_ref [rad/s].
        status: IkStatus flags.
        feet_residual: |ẋ_feet − J_feet δv| after the solve [m/s, rad/s].
        com_error: |c_target − c| at the linearisation point [m].
        foot_errors: (left, right) position error norms [m] at the linearisation point.
        dv: the full solution δv (nv) including the (uncommanded) base part.
    """

    positions: FloatArray
    velocities: FloatArray
    status: IkStatus
    feet_residual: float
    com_error: float
    foot_errors: tuple[float, float]
    dv: FloatArray


def damped_pinv(J: FloatArray, damping: float) -> FloatArray:
    """Damped least-squares inverse Jᵀ(JJᵀ + λ²I)⁻¹ (λ = damping)."""
    m = J.shape[0]
    A = J @ J.T + (damping**2) * np.eye(m)
    return np.asarray(np.linalg.solve(A, J).T, dtype=float)


def prioritized_solve(
    levels: list[tuple[FloatArray, FloatArray]],
    n: int,
    damping: float,
    rank_tolerance: float = 1e-6,
    locked: NDArray[np.bool_] | None = None,
) -> tuple[FloatArray, list[FloatArray]]:
    """Solve the task hierarchy (IK) for δv; returns δv and the projector after each level.

    Args:
        levels: (J_k, ẋ_k) per priority level, highest first.
        n: number of velocity variables.
        damping: λ of the damped pseudo-inverse.
        rank_tolerance: relative cut-off of the exact pseudo-inverse used for N_k.
        locked: variables forced to zero (their columns removed), e.g. joints at a limit.
    """
    N = np.eye(n)
    if locked is not None:
        N[locked, :] = 0.0
        N[:, locked] = 0.0
    dv = np.zeros(n)
    projectors: list[FloatArray] = []
    for J, xdot in levels:
        JN = J @ N
        dv = dv + damped_pinv(JN, damping) @ (xdot - J @ dv)
        N = N - np.linalg.pinv(JN, rcond=rank_tolerance) @ JN
        projectors.append(N.copy())
    return dv, projectors


def _orientation_error(R_target: FloatArray, R: FloatArray) -> FloatArray:
    """World-frame rotation vector taking R to R_target: log(R_target Rᵀ) [rad]."""
    return np.asarray(pin.log3(R_target @ R.T), dtype=float)


class WholeBodyIK:
    """Prioritized floating-base differential IK producing joint position/velocity targets."""

    def __init__(
        self,
        robot: Robot,
        params: IkParameters,
        *,
        left_frame: str = "left_foot",
        right_frame: str = "right_foot",
        pelvis_frame: str | None = None,
    ) -> None:
        self.robot = robot
        self.params = params
        self.model = robot.model
        self.data = robot.model.createData()
        self.data_measured = robot.model.createData()
        self.left_id = robot.frame_id(left_frame)
        self.right_id = robot.frame_id(right_frame)
        self.pelvis_id = robot.frame_id(pelvis_frame or robot.root_body)
        self.idx_q = np.array([j.idx_q for j in robot.joints], dtype=int)
        self.idx_v = np.array([j.idx_v for j in robot.joints], dtype=int)
        lo = np.asarray(self.model.lowerPositionLimit, dtype=float)[self.idx_q]
        hi = np.asarray(self.model.upperPositionLimit, dtype=float)[self.idx_q]
        self.lower = lo + params.limit_margin
        self.upper = hi - params.limit_margin
        vlim = np.asarray(self.model.velocityLimit, dtype=float)[self.idx_v]
        self.vmax = np.minimum(np.where(np.isfinite(vlim), vlim, np.inf), params.max_joint_velocity)
        nj = len(self.idx_q)
        self.q_ref = np.zeros(nj)
        self.posture = np.zeros(nj)
        self._last: IkResult | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint order of every joint vector here."""
        return self.robot.joint_names

    def reset(self, q_measured: ArrayLike, posture: ArrayLike | None = None) -> None:
        """Start the internal reference at the measured joints (Pinocchio q, nq)."""
        q = np.asarray(q_measured, dtype=float)
        self.q_ref = np.clip(q[self.idx_q].copy(), self.lower, self.upper)
        self.posture = self.q_ref.copy() if posture is None else np.asarray(posture, dtype=float)
        self._last = IkResult(
            positions=self.q_ref.copy(),
            velocities=np.zeros(len(self.q_ref)),
            status=IkStatus.OK,
            feet_residual=0.0,
            com_error=0.0,
            foot_errors=(0.0, 0.0),
            dv=np.zeros(self.model.nv),
        )

    def _held(self) -> IkResult:
        assert self._last is not None
        last = self._last
        return IkResult(
            positions=last.positions.copy(),
            velocities=np.zeros_like(last.velocities),
            status=IkStatus.INVALID_INPUT,
            feet_residual=last.feet_residual,
            com_error=last.com_error,
            foot_errors=last.foot_errors,
            dv=np.zeros(self.model.nv),
        )

    def _leg_columns(self, frame_id: int) -> NDArray[np.intp]:
        """Velocity indices of the joints between the root and frame `frame_id` (its leg)."""
        joint = self.model.frames[frame_id].parentJoint
        out: list[int] = []
        for j in self.model.supports[joint]:
            jm = self.model.joints[j]
            if j == 0 or jm.nv == 6:
                continue
            out.extend(range(jm.idx_v, jm.idx_v + jm.nv))
        return np.asarray(out, dtype=np.intp)

    def linearization_point(self, q_measured: FloatArray) -> FloatArray:
        """q_ik: measured base with q_ref joints ("internal") or the measured q."""
        q = np.asarray(q_measured, dtype=float).copy()
        if self.params.linearize_at == "internal":
            q[self.idx_q] = self.q_ref  # "measured" and "hybrid" keep the measured joints
        return q

    def task_levels(
        self, q: FloatArray, targets: IkTargets, q_measured: FloatArray | None = None
    ) -> tuple[list[tuple[FloatArray, FloatArray]], dict[str, float]]:
        """Build the (J, ẋ) levels of (IK) at configuration q.

        Feet flagged in ``targets.support`` take their pose error from ``q_measured`` (the
        real sole on the ground) instead of from q (see `IkTargets.support`).
        """
        p = self.params
        model, data = self.model, self.data
        measured_poses: dict[str, pin.SE3] = {}
        if q_measured is not None and any(targets.support):
            pin.framesForwardKinematics(model, self.data_measured, q_measured)
            for name, fid, flag in (
                ("left", self.left_id, targets.support[0]),
                ("right", self.right_id, targets.support[1]),
            ):
                if flag:
                    measured_poses[name] = self.data_measured.oMf[fid]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        rows: list[FloatArray] = []
        xdots: list[FloatArray] = []
        swing_rows: list[FloatArray] = []
        swing_xdots: list[FloatArray] = []
        errs: dict[str, float] = {}
        # Demote the swing foot only in single support (exactly one foot in the air).
        demote = p.swing_foot_priority == 3 and sum(targets.swing) == 1
        for name, fid, pos, rot, vel, in_air in (
            (
                "left",
                self.left_id,
                targets.left_position,
                targets.left_rotation,
                targets.left_velocity,
                targets.swing[0],
            ),
            (
                "right",
                self.right_id,
                targets.right_position,
                targets.right_rotation,
                targets.right_velocity,
                targets.swing[1],
            ),
        ):
            M = measured_poses.get(name, data.oMf[fid])
            J = pin.getFrameJacobian(model, data, fid, frame)
            e_lin = np.asarray(pos, dtype=float) - M.translation
            e_ang = _orientation_error(np.asarray(rot, dtype=float), M.rotation)
            xdot = np.asarray(vel, dtype=float) + p.foot_gain * np.concatenate([e_lin, e_ang])
            if demote and in_air:
                swing_rows.append(J)
                swing_xdots.append(xdot)
            else:
                rows.append(J)
                xdots.append(xdot)
            errs[name] = float(np.linalg.norm(e_lin))
        level1 = (np.vstack(rows), np.concatenate(xdots))

        com = np.asarray(pin.centerOfMass(model, data, q, False), dtype=float)
        J_com = np.asarray(pin.jacobianCenterOfMass(model, data, q, False), dtype=float)
        e_com = np.asarray(targets.com_position, dtype=float) - com
        errs["com"] = float(np.linalg.norm(e_com))
        J_pel = pin.getFrameJacobian(model, data, self.pelvis_id, frame)[3:6]
        e_pel = _orientation_error(
            np.asarray(targets.pelvis_rotation, dtype=float), data.oMf[self.pelvis_id].rotation
        )
        xdot_com = np.asarray(targets.com_velocity, dtype=float) + p.com_gain * e_com
        height: tuple[FloatArray, FloatArray] | None = None
        priority = targets.com_height_priority or p.com_height_priority
        if demote:
            priority = 2  # the base height too must be fixed before the swing foot's level
        if priority == 2:
            level2 = (np.vstack([J_com, J_pel]), np.concatenate([xdot_com, p.pelvis_gain * e_pel]))
        else:
            level2 = (
                np.vstack([J_com[:2], J_pel]),
                np.concatenate([xdot_com[:2], p.pelvis_gain * e_pel]),
            )
            height = (J_com[2:3], xdot_com[2:3])

        posture = (
            self.posture if targets.posture is None else np.asarray(targets.posture, dtype=float)
        )
        J_post = np.zeros((len(self.idx_v), model.nv))
        J_post[np.arange(len(self.idx_v)), self.idx_v] = 1.0
        w = p.posture_weight
        level3 = (w * J_post, w * p.posture_gain * (posture - q[self.idx_q]))
        if height is not None:
            level3 = (np.vstack([height[0], level3[0]]), np.concatenate([height[1], level3[1]]))
        if swing_rows:
            swing_level = (np.vstack(swing_rows), np.concatenate(swing_xdots))
            # Stance leg for the body, swing leg for the foot: the COM and pelvis tasks may
            # not use the swing leg (else a COM error is "corrected" by flinging the swing
            # foot), and the swing foot comes after them, so it cannot move the base.
            J2 = level2[0].copy()
            J2[:, self._leg_columns(self.left_id if targets.swing[0] else self.right_id)] = 0.0
            level2 = (J2, level2[1])
            return [level1, level2, swing_level, level3], errs
        return [level1, level2, level3], errs

    def solve(self, q_measured: ArrayLike, targets: IkTargets) -> IkResult:
        """One IK tick: targets + measured Pinocchio q (nq) → joint position/velocity targets."""
        p = self.params
        q_meas = np.asarray(q_measured, dtype=float)
        if self._last is None:
            if q_meas.shape == (self.model.nq,) and np.all(np.isfinite(q_meas)):
                self.reset(q_meas)
            else:
                raise ConfigError("WholeBodyIK.solve needs a finite first state (or call reset)")
        if (
            q_meas.shape != (self.model.nq,)
            or not np.all(np.isfinite(q_meas))
            or not targets.is_finite()
        ):
            return self._held()
        q = self.linearization_point(q_meas)
        levels, errs = self.task_levels(q, targets, q_meas)
        nv = self.model.nv
        status = IkStatus.OK
        locked = np.zeros(nv, dtype=bool)
        q_base_ref = q_meas[self.idx_q] if p.linearize_at == "measured" else self.q_ref
        # Weighted minimum norm (cost w_b on base velocities): solve for u with dv = S u,
        # S = diag(1/√w_b (base), 1 (joints)); the priorities are kept exactly in u.
        column_scale = np.ones(nv)
        column_scale[:6] = 1.0 / np.sqrt(p.base_weight)
        scaled = [(J * column_scale, x) for J, x in levels]
        dv = np.zeros(nv)
        q_new = q_base_ref.copy()
        for _ in range(3):
            u, _proj = prioritized_solve(scaled, nv, p.damping, p.rank_tolerance, locked)
            dv = column_scale * u
            if not np.all(np.isfinite(dv)):
                return self._held()
            dq = dv[self.idx_v]
            peak = float(np.max(np.abs(dq) / self.vmax)) if len(dq) else 0.0
            if peak > 1.0:
                dq = dq / peak
                status |= IkStatus.VELOCITY_LIMIT
            q_new = q_base_ref + dq * p.dt
            out = (q_new < self.lower) | (q_new > self.upper)
            if not np.any(out):
                break
            status |= IkStatus.JOINT_LIMIT
            # Lock the offending joints and re-solve so the other joints take over (section 3.2).
            locked[self.idx_v[out]] = True
        q_new = np.clip(q_new, self.lower, self.upper)
        if p.linearize_at != "measured":
            lo = q_meas[self.idx_q] - p.max_reference_deviation
            hi = q_meas[self.idx_q] + p.max_reference_deviation
            if np.any(q_new < lo) or np.any(q_new > hi):
                status |= IkStatus.DEVIATION_LIMIT
                q_new = np.clip(q_new, lo, hi)
                q_new = np.clip(q_new, self.lower, self.upper)
        # Feet rows: level 1, plus the demoted swing foot (level 3 of 4) in single support.
        feet = [levels[0]] + ([levels[2]] if len(levels) == 4 else [])
        J1 = np.vstack([J for J, _ in feet])
        x1 = np.concatenate([x for _, x in feet])
        dv_cmd = dv.copy()
        residual = float(np.linalg.norm(x1 - J1 @ dv_cmd))
        if residual > p.feet_residual_tolerance:
            status |= IkStatus.INFEASIBLE
        velocities = (q_new - q_base_ref) / p.dt
        if not (np.all(np.isfinite(q_new)) and np.all(np.isfinite(velocities))):
            return self._held()
        self.q_ref = q_new.copy()
        result = IkResult(
            positions=q_new,
            velocities=velocities,
            status=status,
            feet_residual=residual,
            com_error=errs["com"],
            foot_errors=(errs["left"], errs["right"]),
            dv=dv_cmd,
        )
        self._last = result
        return result

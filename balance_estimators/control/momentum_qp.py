"""Torque-level whole-body control: one QP over joint accelerations and contact forces.

The IK + PD servo tracker (`whole_body_ik.py`) cannot know where the foot's centre of
pressure is: a COM request the sole cannot carry saturates the stance ankle and rolls the
foot onto its toe. This controller solves, every control tick, for the generalized
acceleration q̈ (nv) and the contact forces of the supporting soles together, with the
floating-base equations of motion

    M(q) q̈ + h(q, q̇) = Sᵀ τ + Σ_c J_cᵀ w_c                                        (EoM)

as a constraint, so every command is one the feet can carry. Each support sole is four corner
points (pulled ``sole_margin`` towards the sole centre) with a four-sided friction pyramid;
the contact wrench at the sole frame origin is w_c = G_c β_c, β_c ≥ 0 (16 coefficients per
foot), which makes the COP stay inside the sole and the forces push, never pull, by
construction (the thesis's support-polygon condition, section 2.1, as a constraint).

Variables x = (q̈, β). Cost Σ_i w_i ‖A_i x − a_i‖² + ε_q ‖q̈‖² + ε_f ‖β‖² over the tasks

* support soles (6 rows each): J_c q̈ + J̇_c q̇ = −k_c J_c q̇ (stay put, damp slip);
* linear momentum (3): (A_G q̈ + Ȧ_G q̇)_lin / m = c̈* = k_p (c* − c) + k_d (ċ* − ċ): the COM
  target of the gait, i.e. the leaning law of Fig. 4.6b (ċ* = K·(S̄ − S)) at force level;
* angular momentum (3): (A_G q̈ + Ȧ_G q̇)_ang / m = −k_k k_G / m (damp the centroidal spin);
* moving soles (6 each): J q̈ + J̇ q̇ = k_p e + k_d (v* − v) with e the pose error;
* pelvis orientation (3): angular acceleration k_p log(R* Rᵀ) − k_d ω;
* posture (joints): q̈_j = k_p (q_ref − q) + k_d (q̇_ref − q̇) towards the IK's reference.

Subject to the base rows of (EoM) (6 equalities), the joint torque limits
−τ_max ≤ M_j q̈ + h_j − Σ J_c,jᵀ w_c ≤ τ_max, and β ≥ 0. The problem is always feasible
(τ = 0, β = 0 and the free-fall q̈ satisfy it), so ProxQP (``proxsuite``) only reports
non-convergence, which is flagged. The joint torques τ are read off the joint rows of (EoM).
A problem with an entry beyond ``MomentumQP.max_problem_magnitude`` (a finite but absurd
target) is not solved, and a non-finite solution is not used (nor kept as the next warm
start): both give the INVALID_INPUT fallback.

On PD servos (the sim bridge's command is position, velocity and effort per joint) the
torque is sent as the feed-forward effort and the servo targets follow the predicted motion
over one command period T: q* = q + q̇ T/2 + q̈ T²/8, q̇* = q̇ + q̈ T/2 (the mid-period state), so
that the servo adds nothing while the robot moves as the model predicts and only corrects
what the model missed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import IntFlag
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.control._proxsuite import proxsuite
from balance_estimators.errors import ConfigError
from balance_estimators.robot import Robot

__all__ = [
    "FrameTarget",
    "MomentumQP",
    "QpParameters",
    "QpResult",
    "QpStatus",
    "QpTargets",
    "contact_basis",
]

FloatArray = NDArray[np.float64]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
GENERATORS_PER_CORNER = 4


class QpStatus(IntFlag):
    """Diagnostics of one QP solve (flags combine)."""

    OK = 0
    NOT_CONVERGED = 1  # ProxQP stopped before its tolerance: the last iterate is used
    INVALID_INPUT = 2  # NaN/inf or absurd magnitudes in the state, targets or solution:
    # zero acceleration and torques, servo targets at the current joint positions
    TORQUE_LIMIT = 4  # at least one joint torque is at its limit


@dataclass(frozen=True)
class QpParameters:
    """Gains, weights and limits of the momentum QP (SI units).

    Attributes:
        dt: command period T [s] (the servo targets predict the motion over it).
        friction: Coulomb coefficient of the friction pyramid [-] (below the simulated 1.0).
        sole_margin: contact corners pulled this far towards the sole centre [m].
        com_kp [1/s²], com_kd [1/s]: COM acceleration feedback.
        angular_momentum_kd: centroidal angular momentum damping [1/s].
        contact_kd: support sole velocity damping [1/s].
        foot_kp [1/s²], foot_kd [1/s]: moving sole pose feedback.
        pelvis_kp [1/s²], pelvis_kd [1/s]: pelvis orientation feedback.
        posture_kp [1/s²], posture_kd [1/s]: joint feedback towards the posture reference.
        contact_weight, com_weight, angular_momentum_weight, foot_weight, pelvis_weight,
            posture_weight: task weights w_i (rows in m/s², rad/s²) [-].
        acceleration_regularization, force_regularization: ε_q, ε_f [-]. ε_f = 1e-4 spreads
            the load over the corners a little and keeps ProxQP converging: with 1e-7, 32 of
            900 solves of a push recovery stopped unconverged (up to 6324 iterations); with
            1e-4 none did (at most 61 iterations).
        damping_compensation: add the model's joint viscous damping d·q̇ to τ.
        eps_abs: ProxQP absolute tolerance. Tight, so that a solve is reproducible: two
            processes given states that differ by rounding (the DDS path) got torques 2e-9 N·m
            apart at 1e-9, and the closed loop entered a touchdown one tick apart.
    """

    dt: float = 0.005
    friction: float = 0.7
    sole_margin: float = 0.005
    com_kp: float = 150.0
    com_kd: float = 25.0
    angular_momentum_kd: float = 5.0
    contact_kd: float = 20.0
    foot_kp: float = 400.0
    foot_kd: float = 40.0
    pelvis_kp: float = 150.0
    pelvis_kd: float = 25.0
    posture_kp: float = 100.0
    posture_kd: float = 20.0
    contact_weight: float = 100.0
    com_weight: float = 10.0
    angular_momentum_weight: float = 0.1
    foot_weight: float = 10.0
    pelvis_weight: float = 1.0
    posture_weight: float = 0.05
    acceleration_regularization: float = 1e-5
    force_regularization: float = 1e-4
    damping_compensation: bool = True
    eps_abs: float = 1e-11

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                continue
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"QpParameters.{f.name} must be finite and >= 0; got {value!r}")
        if self.dt <= 0.0 or self.eps_abs <= 0.0:
            raise ConfigError(
                f"QpParameters dt and eps_abs must be > 0; got {self.dt}, {self.eps_abs}"
            )

    @staticmethod
    def from_mapping(values: dict[str, Any]) -> QpParameters:
        """Parameters from a mapping of field names; unknown keys raise ConfigError."""
        known = {f.name for f in fields(QpParameters)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ConfigError(f"unknown QP parameters {unknown}; known: {sorted(known)}")
        return QpParameters(**values)


@dataclass(frozen=True)
class FrameTarget:
    """Pose target of one frame: position [m], rotation (3×3), world velocities [m/s, rad/s]."""

    frame: int
    position: FloatArray
    rotation: FloatArray
    linear_velocity: FloatArray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: FloatArray = field(default_factory=lambda: np.zeros(3))

    @staticmethod
    def from_pose(frame: int, pose: Any) -> FrameTarget:
        """The target of ``frame`` from a pose sample (position, rotation, world velocities)."""
        return FrameTarget(
            frame, pose.position, pose.rotation, pose.linear_velocity, pose.angular_velocity
        )


@dataclass(frozen=True)
class QpTargets:
    """What one QP tick is asked for (world frame).

    Attributes:
        com_position [m], com_velocity [m/s]: COM targets.
        pelvis_rotation: orientation target of the root body (3×3).
        support: frame ids of the soles in contact that carry load.
        moving: pose targets of the other soles.
        posture, posture_velocity: joint reference [rad, rad/s] (robot.joint_names order).
    """

    com_position: FloatArray
    com_velocity: FloatArray
    pelvis_rotation: FloatArray
    support: tuple[int, ...]
    moving: tuple[FrameTarget, ...]
    posture: FloatArray
    posture_velocity: FloatArray

    def is_finite(self) -> bool:
        arrays = [self.com_position, self.com_velocity, self.pelvis_rotation, self.posture]
        arrays.append(self.posture_velocity)
        for m in self.moving:
            arrays += [m.position, m.rotation, m.linear_velocity, m.angular_velocity]
        return all(bool(np.all(np.isfinite(a))) for a in arrays)


@dataclass(frozen=True)
class QpResult:
    """One solve (joint vectors in robot.joint_names order).

    Attributes:
        torques: joint torques τ [N·m] (feed-forward effort).
        positions, velocities: servo targets of the predicted mid-period state [rad, rad/s]
            (positions clipped to the joint limits).
        acceleration: q̈ (nv) [m/s², rad/s²].
        wrenches: contact wrench per support frame (force [N], moment at the frame origin
            [N·m]; world axes).
        status: QpStatus flags.
        iterations: ProxQP iterations.
    """

    torques: FloatArray
    positions: FloatArray
    velocities: FloatArray
    acceleration: FloatArray
    wrenches: dict[int, FloatArray]
    status: QpStatus
    iterations: int


def contact_basis(corners_world: FloatArray, origin: FloatArray, friction: float) -> FloatArray:
    """G (6 × 4k): wrench at ``origin`` (world axes) of unit forces along the pyramid edges.

    Each corner p_i gets four generators u = (±μ, 0, 1)/‖·‖, (0, ±μ, 1)/‖·‖; column j of G is
    (u_j, (p_i − origin) × u_j). A wrench G β with β ≥ 0 has its COP in the corners' convex
    hull and its force inside the friction cone's inscribed pyramid.
    """
    mu = float(friction)
    dirs = np.array([[mu, 0, 1], [-mu, 0, 1], [0, mu, 1], [0, -mu, 1]], dtype=float)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    cols = []
    for p in np.asarray(corners_world, dtype=float):
        r = p - origin
        for u in dirs:
            cols.append(np.concatenate([u, np.cross(r, u)]))
    return np.array(cols).T


class MomentumQP:
    """The QP of the module docstring for one floating-base robot.

    Args:
        robot: Pinocchio model (free flyer first) with effort limits.
        sole_corners: per sole frame id, its contact corners in the frame (k × 3) [m].
        params: gains and weights.
        root_frame: frame whose orientation the pelvis task controls.
    """

    max_problem_magnitude: float = 1e9
    """Largest |entry| of the QP data (H, g, constraint matrices and bounds, SI units) that is
    solved; beyond it the tick is INVALID_INPUT. Normal ticks stay below ~1e6 (the torque
    bounds of joints without an effort limit); 1e9 is a COM target ~700 km away. ProxQP
    squares its data: a 1e150 m target gave a NaN solution."""

    def __init__(
        self,
        robot: Robot,
        sole_corners: dict[int, ArrayLike],
        params: QpParameters | None = None,
        *,
        root_frame: str = "pelvis",
    ) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.params = params or QpParameters()
        if not self.model.existFrame(root_frame):
            raise ConfigError(f'root frame "{root_frame}" is not in the model')
        self.root_id = self.model.getFrameId(root_frame)
        self.corners: dict[int, FloatArray] = {}
        for fid, pts in sole_corners.items():
            a = np.asarray(pts, dtype=float).reshape(-1, 3)
            centre = a.mean(axis=0)
            d = a - centre
            n = np.linalg.norm(d[:, :2], axis=1, keepdims=True)
            shrink = np.where(
                n > 0, np.minimum(self.params.sole_margin, n) / np.maximum(n, 1e-12), 0
            )
            a = a - d * np.hstack([shrink, shrink, np.zeros_like(shrink)])
            self.corners[int(fid)] = a
        nv = self.model.nv
        self.nv = nv
        self.tau_max = np.asarray(self.model.effortLimit[6:], dtype=float).copy()
        self.tau_max[~np.isfinite(self.tau_max)] = 1e6
        self.joint_damping = np.asarray(self.model.damping[6:], dtype=float).copy()
        self.lower = np.asarray(self.model.lowerPositionLimit[7:], dtype=float).copy()
        self.upper = np.asarray(self.model.upperPositionLimit[7:], dtype=float).copy()
        if self.model.nq - 7 != nv - 6:
            raise ConfigError(
                "MomentumQP needs a free-flyer root and 1-DoF joints (nq − 7 = nv − 6)"
            )
        self.mass = float(pin.computeTotalMass(self.model))
        self._joint_selection = np.hstack([np.zeros((nv - 6, 6)), np.eye(nv - 6)])
        self._solvers: dict[int, Any] = {}
        self._initialized: set[int] = set()
        self.last_wrenches: dict[int, FloatArray] = {}

    def _solver(self, n: int) -> Any:
        qp = self._solvers.get(n)
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(n, 6, self.nv - 6, True)
            qp.settings.eps_abs = self.params.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = 200
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            qp.settings.verbose = False
            self._solvers[n] = qp
        return qp

    def solve(self, q: ArrayLike, v: ArrayLike, targets: QpTargets) -> QpResult:
        """Joint torques and servo targets for state (q, v) (Pinocchio conventions)."""
        p = self.params
        model, data, nv = self.model, self.data, self.nv
        qa = np.asarray(q, dtype=float)
        va = np.asarray(v, dtype=float)
        if not (
            qa.shape == (model.nq,)
            and va.shape == (nv,)
            and np.all(np.isfinite(qa))
            and np.all(np.isfinite(va))
            and targets.is_finite()
        ):
            return self._fallback(qa, va)
        pin.forwardKinematics(model, data, qa, va, np.zeros(nv))
        pin.computeJointJacobians(model, data, qa)
        pin.updateFramePlacements(model, data)
        M = pin.crba(model, data, qa)
        M = np.triu(M) + np.triu(M, 1).T
        h = np.asarray(pin.nonLinearEffects(model, data, qa, va), dtype=float)
        pin.computeCentroidalMapTimeVariation(model, data, qa, va)
        Ag = np.asarray(data.Ag, dtype=float)
        dAg_v = np.asarray(data.dAg, dtype=float) @ va
        hg = Ag @ va
        com = np.asarray(data.com[0], dtype=float)  # filled by the centroidal map
        mass = self.mass
        vcom = hg[:3] / mass

        support = [f for f in targets.support if f in self.corners]
        nb = GENERATORS_PER_CORNER * sum(len(self.corners[f]) for f in support)
        n = nv + nb
        rows: list[tuple[FloatArray, FloatArray, float]] = []  # (A, b, weight), A over q̈

        Gs: list[FloatArray] = []
        Js: list[FloatArray] = []
        for fid in support:
            J = pin.getFrameJacobian(model, data, fid, LWA)
            drift = self._drift(fid)
            vel = J @ va
            rows.append((J, -drift - p.contact_kd * vel, p.contact_weight))
            oMf = data.oMf[fid]
            corners_w = oMf.translation + self.corners[fid] @ oMf.rotation.T
            Gs.append(contact_basis(corners_w, oMf.translation, p.friction))
            Js.append(J)

        cdd = p.com_kp * (targets.com_position - com) + p.com_kd * (targets.com_velocity - vcom)
        rows.append((Ag[:3] / mass, cdd - dAg_v[:3] / mass, p.com_weight))
        rows.append(
            (
                Ag[3:] / mass,
                (-p.angular_momentum_kd * hg[3:] - dAg_v[3:]) / mass,
                p.angular_momentum_weight,
            )
        )
        for tgt in targets.moving:
            J = pin.getFrameJacobian(model, data, tgt.frame, LWA)
            drift = self._drift(tgt.frame)
            oMf = data.oMf[tgt.frame]
            vel = J @ va
            e_lin = tgt.position - oMf.translation
            e_ang = pin.log3(tgt.rotation @ oMf.rotation.T)
            acc = np.concatenate(
                [
                    p.foot_kp * e_lin + p.foot_kd * (tgt.linear_velocity - vel[:3]),
                    p.foot_kp * e_ang + p.foot_kd * (tgt.angular_velocity - vel[3:]),
                ]
            )
            rows.append((J, acc - drift, p.foot_weight))
        Jr = pin.getFrameJacobian(model, data, self.root_id, LWA)[3:]
        Rr = data.oMf[self.root_id].rotation
        wr = Jr @ va
        dr = self._drift(self.root_id)[3:]
        rows.append(
            (
                Jr,
                p.pelvis_kp * pin.log3(targets.pelvis_rotation @ Rr.T) - p.pelvis_kd * wr - dr,
                p.pelvis_weight,
            )
        )
        Sj = self._joint_selection
        qj = qa[7:]
        rows.append(
            (
                Sj,
                p.posture_kp * (targets.posture - qj)
                + p.posture_kd * (targets.posture_velocity - va[6:]),
                p.posture_weight,
            )
        )

        H = np.zeros((n, n))
        g = np.zeros(n)
        for A, b, w in rows:
            H[:nv, :nv] += w * (A.T @ A)
            g[:nv] -= w * (A.T @ b)
        H[:nv, :nv] += p.acceleration_regularization * np.eye(nv)
        H[nv:, nv:] += p.force_regularization * np.eye(nb)

        # J_cᵀ G for all contacts: generalized forces of the β (nv × nb).
        JtG = np.zeros((nv, nb))
        col = 0
        for J, G in zip(Js, Gs, strict=True):
            JtG[:, col : col + G.shape[1]] = J.T @ G
            col += G.shape[1]
        A_eq = np.hstack([M[:6], -JtG[:6]])
        b_eq = -h[:6]
        C = np.hstack([M[6:], -JtG[6:]])
        lo = -self.tau_max - h[6:]
        hi = self.tau_max - h[6:]
        big = 1e6
        l_box = np.concatenate([np.full(nv, -big), np.zeros(nb)])
        u_box = np.full(n, big)

        data_ok = all(
            bool(np.all(np.abs(a) <= self.max_problem_magnitude))  # False for NaN too
            for a in (H, g, A_eq, b_eq, C, lo, hi)
        )
        if not data_ok:
            return self._fallback(qa, va)
        qp = self._solver(n)
        if n in self._initialized:
            qp.update(H, g, A_eq, b_eq, C, lo, hi, l_box, u_box)
        else:
            qp.init(H, g, A_eq, b_eq, C, lo, hi, l_box, u_box)
            self._initialized.add(n)
        qp.solve()
        status = QpStatus.OK
        if qp.results.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
            status |= QpStatus.NOT_CONVERGED
        x = np.asarray(qp.results.x, dtype=float)
        if not np.all(np.isfinite(x)):
            # ProxQP warm-starts from its previous result: a NaN one would poison every later
            # solve of this size, so the next tick starts from a new solver, cold.
            del self._solvers[n]
            self._initialized.discard(n)
            return self._fallback(qa, va)
        qdd = x[:nv]
        beta = x[nv:]
        tau = M[6:] @ qdd + h[6:] - JtG[6:] @ beta
        if np.any(np.abs(tau) >= self.tau_max - 1e-6):
            status |= QpStatus.TORQUE_LIMIT
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        wrenches: dict[int, FloatArray] = {}
        col = 0
        for fid, G in zip(support, Gs, strict=True):
            wrenches[fid] = G @ beta[col : col + G.shape[1]]
            col += G.shape[1]
        self.last_wrenches = wrenches
        if p.damping_compensation:
            tau = np.clip(tau + self.joint_damping * va[6:], -self.tau_max, self.tau_max)
        T = p.dt
        positions = np.clip(qj + va[6:] * (T / 2) + qdd[6:] * (T * T / 8), self.lower, self.upper)
        velocities = va[6:] + qdd[6:] * (T / 2)
        return QpResult(
            torques=tau,
            positions=positions,
            velocities=velocities,
            acceleration=qdd,
            wrenches=wrenches,
            status=status,
            iterations=int(qp.results.info.iter),
        )

    def cop(self, frame: int, wrench: FloatArray, height: float | None = None) -> FloatArray | None:
        """COP [m] of ``wrench`` (force, moment at the frame origin; world axes) of the last solve.

        On the plane z = height, by default the plane of the sole's contact corners; None
        when the wrench does not push (f_z ≤ 0).
        """
        fz = float(wrench[2])
        if fz <= 1e-9:
            return None
        M = self.data.oMf[frame]
        o = M.translation
        if height is None:
            height = float(np.mean(o[2] + self.corners[frame] @ M.rotation[2]))
        dz = float(height) - float(o[2])
        # zero horizontal moment about (x, y, height): τ_o = (p − o) × f in x and y
        x = float(o[0]) + (-float(wrench[4]) + dz * float(wrench[0])) / fz
        y = float(o[1]) + (float(wrench[3]) + dz * float(wrench[1])) / fz
        return np.array([x, y, float(height)])

    def _drift(self, fid: int) -> FloatArray:
        """J̇ q̇ of frame fid: classical linear and angular acceleration at q̈ = 0 (world axes)."""
        a = pin.getFrameClassicalAcceleration(self.model, self.data, fid, LWA)
        return np.asarray(a.vector, dtype=float)

    def _fallback(self, q: FloatArray, v: FloatArray) -> QpResult:
        nj = self.nv - 6
        qj = q[7:] if q.shape == (self.model.nq,) and np.all(np.isfinite(q)) else np.zeros(nj)
        return QpResult(
            torques=np.zeros(nj),
            positions=np.asarray(qj, dtype=float).copy(),
            velocities=np.zeros(nj),
            acceleration=np.zeros(self.nv),
            wrenches={},
            status=QpStatus.INVALID_INPUT,
            iterations=0,
        )

"""Whole-body tracking of gait targets (Fig. 3.2 right half / Fig. 4.6b "IK + servos").

`WholeBodyTracker` turns one tick of `GaitTargets` (feet poses with velocities, COM position
and velocity targets) and the measured state into a servo command: prioritized differential
IK (`control/whole_body_ik.py`: feet at priority 1, COM and pelvis at 2, posture at 3; in
single support the swing foot, flagged in ``IkTargets.swing``, after the COM and pelvis) plus
static feed-forward torques (`control/feedforward.py`) with the weight shared by the feet
that carry it (``controller="ik"``), or (``controller="qp"``, the default) joint torques from
the momentum QP of `control/momentum_qp.py`, which takes the IK's joint reference as its
posture task and the gait's COM, swing-foot and pelvis targets as its other tasks, with the
feet in contact (not the swing foot in single support) as its supports. Measured on the
biped's standing push grid (16 directions × 8–16 N·s): 99 → 119 of 144 survived with
stepping, 52 → 96 with leaning only. It also measures the feet (forward kinematics of the measured q + contacts),
which the gait state machine needs. No ROS here: `BalanceController` (in-process) and the
`tracking_node` both call it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_estimators.control.feedforward import static_torques
from balance_estimators.control.momentum_qp import (
    FrameTarget,
    MomentumQP,
    QpParameters,
    QpResult,
    QpStatus,
    QpTargets,
)
from balance_estimators.control.whole_body_ik import IkParameters, IkResult, IkTargets, WholeBodyIK
from balance_estimators.gait.feet import Foot, FootState, mean_yaw
from balance_estimators.gait.state_machine import FootGeometry
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.robot import Robot

__all__ = ["FootContactSample", "TrackingCommand", "WholeBodyTracker"]

FloatArray = NDArray[np.float64]
SINGLE_SUPPORT = (GaitState.LIFT, GaitState.SWING, GaitState.DROP)


@dataclass(frozen=True)
class FootContactSample:
    """Measured contact of one foot: flag, vertical force [N], COP [m] (world)."""

    in_contact: bool
    normal_force: float
    cop: FloatArray


@dataclass(frozen=True)
class TrackingCommand:
    """Servo command of one tick: joint order, positions [rad], velocities [rad/s],
    feed-forward efforts [N·m], the IK result (status flags, residuals) and, with the
    torque-level controller, the QP result (torques, contact wrenches)."""

    joint_names: tuple[str, ...]
    positions: FloatArray
    velocities: FloatArray
    efforts: FloatArray
    ik: IkResult
    qp: QpResult | None = None


def _yaw_rotation(yaw: float) -> FloatArray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class WholeBodyTracker:
    """Gait targets → prioritized IK → servo positions/velocities + static feed-forward.

    Args:
        robot: the robot model (Pinocchio conventions).
        left_geometry, right_geometry: sole corners in the foot frames.
        ik: IK parameters (gains, limits, dt).
        left_frame, right_frame: Pinocchio frame names of the soles.
        feedforward: add static gravity torques at the commanded posture.
        measured_support_error: in single support, servo the stance foot's measured pose
            error (True), in every contact state too ("all"), or never (False).
        adaptive_height_priority: COM height at IK level 2 in single support, 3 otherwise.
        controller: "ik" (IK reference + static feed-forward on the PD servos) or "qp"
            (`control/momentum_qp.py`: joint torques from a momentum QP with contact forces,
            the IK's reference as its posture task, servo targets on the predicted motion).
        qp: parameters of the momentum QP.
        swing_leg_ik: with the QP, servo the swing leg (joints named after the swing foot's
            side, ``left_``/``right_``) to the IK reference in single support.
    """

    def __init__(
        self,
        robot: Robot,
        left_geometry: FootGeometry,
        right_geometry: FootGeometry,
        ik: IkParameters | None = None,
        *,
        left_frame: str = "left_foot",
        right_frame: str = "right_foot",
        feedforward: bool = True,
        measured_support_error: bool | str = True,
        adaptive_height_priority: bool = False,
        controller: str = "qp",
        qp: QpParameters | None = None,
        swing_leg_ik: bool = True,
    ) -> None:
        if controller not in ("ik", "qp"):
            raise ValueError(f'controller must be "ik" or "qp"; got {controller!r}')
        self.robot = robot
        self.geometry = {Foot.LEFT: left_geometry, Foot.RIGHT: right_geometry}
        self.ik = WholeBodyIK(
            robot, ik or IkParameters(), left_frame=left_frame, right_frame=right_frame
        )
        self.feedforward = feedforward
        self.measured_support_error = measured_support_error
        self.adaptive_height_priority = adaptive_height_priority
        self.data = robot.model.createData()
        self._ff_data = robot.model.createData()
        self._started = False
        self.controller = controller
        self.swing_leg_ik = swing_leg_ik
        self.qp: MomentumQP | None = None
        if controller == "qp":
            self.qp = MomentumQP(
                robot,
                {
                    self.ik.left_id: left_geometry.corners_local,
                    self.ik.right_id: right_geometry.corners_local,
                },
                qp or QpParameters(dt=self.ik.params.dt),
            )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint order of the commands."""
        return self.ik.joint_names

    def reset(self, q: FloatArray) -> None:
        """Restart the IK integration from the measured configuration q."""
        self.ik.reset(np.asarray(q, dtype=float))
        self._started = True

    def measure_feet(
        self, q: FloatArray, contacts: Mapping[Foot, FootContactSample]
    ) -> tuple[FootState, FootState]:
        """Foot states from forward kinematics of the measured q and the measured contacts."""
        pin.framesForwardKinematics(self.robot.model, self.data, q)
        out = []
        for foot, fid in ((Foot.LEFT, self.ik.left_id), (Foot.RIGHT, self.ik.right_id)):
            M = self.data.oMf[fid]
            c = contacts[foot]
            corners = M.translation + self.geometry[foot].corners_local @ M.rotation.T
            out.append(
                FootState(
                    position=M.translation.copy(),
                    rotation=M.rotation.copy(),
                    corners=corners,
                    in_contact=bool(c.in_contact),
                    normal_force=float(c.normal_force),
                    cop=np.asarray(c.cop, dtype=float) if c.in_contact else None,
                )
            )
        return out[0], out[1]

    def track(
        self,
        q: FloatArray,
        targets: GaitTargets,
        left: FootState,
        right: FootState,
        v: FloatArray | None = None,
    ) -> TrackingCommand:
        """One tick for `targets` at the measured q, v (Pinocchio conventions).

        The "qp" controller needs the measured velocity v; without it the IK command is sent.
        """
        qa = np.asarray(q, dtype=float)
        if not self._started:
            self.reset(qa)
        yaw = mean_yaw(targets.left_foot.yaw, targets.right_foot.yaw)
        ik_targets = IkTargets(
            left_position=targets.left_foot.position,
            left_rotation=targets.left_foot.rotation,
            right_position=targets.right_foot.position,
            right_rotation=targets.right_foot.rotation,
            com_position=targets.com_position,
            com_velocity=targets.com_velocity,
            left_velocity=np.concatenate(
                [targets.left_foot.linear_velocity, targets.left_foot.angular_velocity]
            ),
            right_velocity=np.concatenate(
                [targets.right_foot.linear_velocity, targets.right_foot.angular_velocity]
            ),
            pelvis_rotation=_yaw_rotation(yaw),
            support=self._support(targets, left, right),
            com_height_priority=self._height_priority(targets),
            swing=self._swing(targets),
        )
        res = self.ik.solve(qa, ik_targets)
        if self.qp is not None and v is not None:
            qp_res = self.qp.solve(
                qa,
                np.asarray(v, dtype=float),
                self._qp_targets(targets, res, left, right, ik_targets),
            )
            if not qp_res.status & QpStatus.INVALID_INPUT:
                positions, velocities = qp_res.positions, qp_res.velocities
                swing = self._swing_leg(targets)
                if swing is not None:
                    positions = np.where(swing, res.positions, positions)
                    velocities = np.where(swing, res.velocities, velocities)
                return TrackingCommand(
                    self.joint_names, positions, velocities, qp_res.torques, res, qp_res
                )
        efforts = np.zeros(len(res.positions))
        if self.feedforward:
            efforts = self._feedforward(qa, res, targets, left, right)
        return TrackingCommand(self.joint_names, res.positions, res.velocities, efforts, res)

    def _swing_leg(self, targets: GaitTargets) -> NDArray[np.bool_] | None:
        """Joints whose servo targets are the IK's with the QP: the swing leg in single support.

        The QP alone sacrifices the swing foot when the stance leg saturates (the 10 N·m
        stance ankle yaw, the 50 N·m hip pitch): the trailing foot of a walking step rose
        3 cm in 0.2 s instead of the Lift spline's 0.08 s while the COM fell sideways. Servoing
        the swing leg to the IK reference, with the QP torques as feed-forward, keeps the
        swing on its spline (walking sweep over 3 shifted speed grids: 4.4 → 6.4 s mean time
        to fall; with the walking Settle change of the state machine, measured together:
        mid-swing push grid 28 → 41 of 64, standing grid 119 → 121 of 144).
        """
        if not self.swing_leg_ik or targets.state not in SINGLE_SUPPORT:
            return None
        prefix = f"{targets.swing_foot.label}_"
        return np.array([n.startswith(prefix) for n in self.joint_names])

    def _qp_targets(
        self,
        targets: GaitTargets,
        res: IkResult,
        left: FootState,
        right: FootState,
        ik_targets: IkTargets,
    ) -> QpTargets:
        """QP tasks: feet in contact carry load (not the swing foot in single support)."""
        single = targets.state in SINGLE_SUPPORT
        support: list[int] = []
        moving: list[FrameTarget] = []
        for foot, fid, fs in (
            (Foot.LEFT, self.ik.left_id, left),
            (Foot.RIGHT, self.ik.right_id, right),
        ):
            lifting = single and foot is targets.swing_foot
            if fs.in_contact and not lifting:
                support.append(fid)
            else:
                moving.append(FrameTarget.from_pose(fid, targets.foot(foot)))
        return QpTargets(
            com_position=targets.com_position,
            com_velocity=targets.com_velocity,
            pelvis_rotation=ik_targets.pelvis_rotation,
            support=tuple(support),
            moving=tuple(moving),
            posture=res.positions,
            posture_velocity=res.velocities,
        )

    def _support(
        self, targets: GaitTargets, left: FootState, right: FootState
    ) -> tuple[bool, bool]:
        """Feet that carry load: the stance foot in single support, feet in contact otherwise."""
        if not self.measured_support_error:
            return (False, False)
        if targets.state in SINGLE_SUPPORT:
            return (targets.stance_foot is Foot.LEFT, targets.stance_foot is Foot.RIGHT)
        if self.measured_support_error == "all":
            return (left.in_contact, right.in_contact)
        return (False, False)

    @staticmethod
    def _swing(targets: GaitTargets) -> tuple[bool, bool]:
        """The foot in the air: the swing foot in single support."""
        if targets.state not in SINGLE_SUPPORT:
            return (False, False)
        return (targets.swing_foot is Foot.LEFT, targets.swing_foot is Foot.RIGHT)

    def _height_priority(self, targets: GaitTargets) -> int | None:
        """COM height with the horizontal COM in single support, with the posture otherwise.

        In double support after a long step the legs cannot reach the Stand height, so the
        height must yield to the feet (level 3); in single support a horizontal COM request
        at level 2 without the height would swing the stance leg upright and lift the COM
        off the ground (a hop), so the height joins level 2 there. Off by default: on the
        biped push grid (5 directions × 9/11/13 N·s) it survived 4/15 against 5/15 without.
        """
        if not self.adaptive_height_priority:
            return None
        single = targets.state in SINGLE_SUPPORT
        return 2 if single else 3

    def _feedforward(
        self, q: FloatArray, res: IkResult, targets: GaitTargets, left: FootState, right: FootState
    ) -> FloatArray:
        """Static torques at the commanded posture, load shared by the supporting feet."""
        q_cmd = q.copy()
        q_cmd[self.ik.idx_q] = res.positions
        single = targets.state in SINGLE_SUPPORT
        frames: list[int] = []
        shares: list[float] = []
        com = targets.com_position
        d = {
            Foot.LEFT: float(np.hypot(*(left.centre[:2] - com[:2]))),
            Foot.RIGHT: float(np.hypot(*(right.centre[:2] - com[:2]))),
        }
        for foot, fid, fs in (
            (Foot.LEFT, self.ik.left_id, left),
            (Foot.RIGHT, self.ik.right_id, right),
        ):
            if single and foot is targets.swing_foot:
                continue
            if not single and not fs.in_contact:
                continue
            frames.append(fid)
            shares.append(d[foot.other] + 1e-3)
        return static_torques(self.robot.model, self._ff_data, q_cmd, frames, shares, self.ik.idx_v)

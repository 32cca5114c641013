"""The balance controller of Fig. 3.2 / Fig. 4.6b: state machine → task targets → IK → servos.

`BalanceController.step` takes one measured state (Pinocchio q, v from the simulator's
ground-truth base and joint encoders), the measured foot contacts and the balance-point
estimates, runs the gait state machine (`state_machine.py`), turns its `GaitTargets` into
IK targets, solves the prioritized IK (`control/whole_body_ik.py`) and adds the static
feed-forward torques (`control/feedforward.py`). It returns the joint command for the PD
servos (positions, velocities, efforts by joint name). No simulator and no ROS here: the
runner (`runner.py`) and the ROS tracking/gait nodes both call it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.control.feedforward import static_torques
from balance_estimators.control.whole_body_ik import IkParameters, IkResult, IkTargets, WholeBodyIK
from balance_estimators.gait.feet import Foot, FootState
from balance_estimators.gait.state_machine import (
    FootGeometry,
    GaitInputs,
    GaitParameters,
    GaitStateMachine,
    ReferenceSample,
)
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.robot import Robot

__all__ = ["BalanceController", "ControlCommand", "FootContactSample"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FootContactSample:
    """Measured contact of one foot: flag, vertical force [N], COP [m] (world)."""

    in_contact: bool
    normal_force: float
    cop: FloatArray


@dataclass(frozen=True)
class ControlCommand:
    """Joint command of one tick plus what produced it.

    Attributes:
        joint_names: joint order of the vectors.
        positions [rad], velocities [rad/s], efforts [N·m]: servo targets / feed-forward.
        targets: the gait targets of this tick.
        ik: the IK result (status flags, residuals).
        left, right: the measured feet the state machine saw.
        com, com_velocity: measured COM [m] and velocity [m/s].
    """

    joint_names: tuple[str, ...]
    positions: FloatArray
    velocities: FloatArray
    efforts: FloatArray
    targets: GaitTargets
    ik: IkResult
    left: FootState
    right: FootState
    com: FloatArray
    com_velocity: FloatArray


def _yaw_rotation(yaw: float) -> FloatArray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class BalanceController:
    """Gait state machine + whole-body IK + static feed-forward for one floating-base biped."""

    def __init__(
        self,
        robot: Robot,
        left_geometry: FootGeometry,
        right_geometry: FootGeometry,
        gait: GaitParameters | None = None,
        ik: IkParameters | None = None,
        *,
        left_frame: str = "left_foot",
        right_frame: str = "right_foot",
        feedforward: bool = True,
        measured_support_error: bool | str = True,
        adaptive_height_priority: bool = False,
    ) -> None:
        self.robot = robot
        self.geometry = {Foot.LEFT: left_geometry, Foot.RIGHT: right_geometry}
        self.gait = GaitStateMachine(gait or GaitParameters(), left_geometry, right_geometry)
        self.ik = WholeBodyIK(
            robot, ik or IkParameters(), left_frame=left_frame, right_frame=right_frame
        )
        self.feedforward = feedforward
        self.measured_support_error = measured_support_error
        self.adaptive_height_priority = adaptive_height_priority
        self.data = robot.model.createData()
        self._ff_data = robot.model.createData()
        self._started = False

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint order of the commands."""
        return self.ik.joint_names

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

    def step(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        contacts: Mapping[Foot, FootContactSample],
        cop: ArrayLike | None,
        estimates: Mapping[str, ReferenceSample],
        cmd_vel: ArrayLike = (0.0, 0.0, 0.0),
    ) -> ControlCommand:
        """One control tick (see the module docstring); q, v in Pinocchio conventions."""
        qa = np.asarray(q, dtype=float)
        va = np.asarray(v, dtype=float)
        model = self.robot.model
        if not self._started:
            self.ik.reset(qa)
            self._started = True
        left, right = self.measure_feet(qa, contacts)
        com = np.asarray(pin.centerOfMass(model, self.data, qa, va), dtype=float).copy()
        com_v = np.asarray(self.data.vcom[0], dtype=float).copy()
        inp = GaitInputs(
            time=float(t),
            com=com,
            com_velocity=com_v,
            left=left,
            right=right,
            cop=None if cop is None else np.asarray(cop, dtype=float),
            estimates=estimates,
            cmd_vel=np.asarray(cmd_vel, dtype=float),
        )
        targets = self.gait.update(inp)
        yaw = 0.5 * (targets.left_foot.yaw + targets.right_foot.yaw)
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
        )
        res = self.ik.solve(qa, ik_targets)
        efforts = np.zeros(len(res.positions))
        if self.feedforward:
            efforts = self._feedforward(qa, res, targets, left, right)
        return ControlCommand(
            joint_names=self.joint_names,
            positions=res.positions,
            velocities=res.velocities,
            efforts=efforts,
            targets=targets,
            ik=res,
            left=left,
            right=right,
            com=com,
            com_velocity=com_v,
        )

    def _support(
        self, targets: GaitTargets, left: FootState, right: FootState
    ) -> tuple[bool, bool]:
        """Feet that carry load: the stance foot in single support, feet in contact otherwise."""
        if not self.measured_support_error:
            return (False, False)
        if targets.state in (GaitState.LIFT, GaitState.SWING, GaitState.DROP):
            return (targets.stance_foot is Foot.LEFT, targets.stance_foot is Foot.RIGHT)
        if self.measured_support_error == "all":
            return (left.in_contact, right.in_contact)
        return (False, False)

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
        single = targets.state in (GaitState.LIFT, GaitState.SWING, GaitState.DROP)
        return 2 if single else 3

    def _feedforward(
        self, q: FloatArray, res: IkResult, targets: GaitTargets, left: FootState, right: FootState
    ) -> FloatArray:
        """Static torques at the commanded posture, load shared by the supporting feet."""
        q_cmd = q.copy()
        q_cmd[self.ik.idx_q] = res.positions
        single = targets.state in (GaitState.LIFT, GaitState.SWING, GaitState.DROP)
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

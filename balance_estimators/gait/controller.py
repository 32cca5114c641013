"""The balance controller of Fig. 3.2 / Fig. 4.6b: state machine → task targets → IK/QP → servos.

`BalanceController.step` takes one measured state (Pinocchio q, v from the simulator's
ground-truth base and joint encoders), the measured foot contacts and the balance-point
estimates, runs the gait state machine (`state_machine.py`) and hands its `GaitTargets` to the
`WholeBodyTracker` (`tracking.py`: prioritized IK, then the momentum QP's joint torques or
static feed-forward). It returns the joint command for the PD servos (positions, velocities,
efforts by joint name). No simulator and no ROS here: the in-process runner (`runner.py`)
calls this; over ROS the same two halves run as `gait_node` (state machine) and
`tracking_node` (tracker).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import centroidal_momentum_state
from balance_estimators.control.momentum_qp import QpParameters
from balance_estimators.control.whole_body_ik import IkParameters, IkResult
from balance_estimators.gait.feet import Foot, FootState
from balance_estimators.gait.state_machine import (
    FootGeometry,
    GaitInputs,
    GaitParameters,
    GaitStateMachine,
    ReferenceSample,
)
from balance_estimators.gait.targets import GaitTargets
from balance_estimators.gait.tracking import FootContactSample, WholeBodyTracker
from balance_estimators.robot import Robot

__all__ = ["BalanceController", "ControlCommand", "FootContactSample"]

FloatArray = NDArray[np.float64]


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


class BalanceController:
    """Gait state machine + whole-body tracker for one floating-base biped (in-process).

    Keyword arguments after ``ik`` go to `WholeBodyTracker`.
    """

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
        controller: str = "qp",
        qp: QpParameters | None = None,
    ) -> None:
        self.robot = robot
        self.gait = GaitStateMachine(gait or GaitParameters(), left_geometry, right_geometry)
        self.tracker = WholeBodyTracker(
            robot,
            left_geometry,
            right_geometry,
            ik,
            left_frame=left_frame,
            right_frame=right_frame,
            feedforward=feedforward,
            measured_support_error=measured_support_error,
            adaptive_height_priority=adaptive_height_priority,
            controller=controller,
            qp=qp,
        )
        self.data = robot.model.createData()

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint order of the commands."""
        return self.tracker.joint_names

    def measure_feet(
        self, q: FloatArray, contacts: Mapping[Foot, FootContactSample]
    ) -> tuple[FootState, FootState]:
        """Foot states from forward kinematics of the measured q and the measured contacts."""
        return self.tracker.measure_feet(q, contacts)

    def step(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        contacts: Mapping[Foot, FootContactSample],
        cop: ArrayLike | None,
        estimates: Mapping[str, ReferenceSample],
        cmd_vel: ArrayLike = (0.0, 0.0, 0.0),
        walking_estimates: Mapping[str, ReferenceSample] | None = None,
    ) -> ControlCommand:
        """One control tick (see the module docstring); q, v in Pinocchio conventions;
        ``walking_estimates``: see `GaitInputs.walking_estimates`."""
        qa = np.asarray(q, dtype=float)
        va = np.asarray(v, dtype=float)
        left, right = self.measure_feet(qa, contacts)
        com, com_v, spin = centroidal_momentum_state(self.robot.model, self.data, qa, va)
        inp = GaitInputs(
            time=float(t),
            com=com,
            com_velocity=com_v,
            specific_angular_momentum=spin,
            left=left,
            right=right,
            cop=None if cop is None else np.asarray(cop, dtype=float),
            estimates=estimates,
            cmd_vel=np.asarray(cmd_vel, dtype=float),
            walking_estimates=walking_estimates,
        )
        targets = self.gait.update(inp)
        cmd = self.tracker.track(qa, targets, left, right, va)
        return ControlCommand(
            joint_names=cmd.joint_names,
            positions=cmd.positions,
            velocities=cmd.velocities,
            efforts=cmd.efforts,
            targets=targets,
            ik=cmd.ik,
            left=left,
            right=right,
            com=com,
            com_velocity=com_v,
        )

"""The per-tick output of the gait state machine, mirroring balance_msgs/msg/GaitTargets."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gait.feet import Foot
from balance_estimators.gait.spline import PoseSample

__all__ = ["GaitState", "GaitTargets"]

FloatArray = NDArray[np.float64]


class GaitState(Enum):
    """States of the symmetric state machine of thesis section 3.2.1 (Fig. 3.3).

    The foot-specific states (Push, Lift, Swing, Drop) carry their foot F in
    `GaitTargets.swing_foot`; the value is the string written to GaitTargets.state.
    """

    STAND = "Stand"
    LEAN = "Lean"
    PUSH = "Push"
    LIFT = "Lift"
    SWING = "Swing"
    DROP = "Drop"
    SETTLE = "Settle"


@dataclass(frozen=True)
class GaitTargets:
    """Task-space targets for one control tick (world frame, SI units).

    Attributes:
        time: time of the inputs these targets answer [s].
        state: current state.
        stance_foot: the supporting foot in Push…Drop, NONE in double support states.
        swing_foot: the stepping foot F in Push…Drop, NONE otherwise.
        com_position: COM position target [m].
        com_velocity: COM velocity target [m/s] (eq. of Fig. 4.6b: K·(S̄ − S) + v_cmd).
        left_foot, right_foot: sole-body pose targets with world-frame velocities.
        reference_estimator: "sfpe", "fpe3d" or "icp".
        reference_point: low-pass filtered reference S [m] (NaN-free; the COM ground projection
            when no estimate has arrived yet).
        tracking_point: where the swing foot is sent [m] (offset from S, clamped to reach).
        desired_reference: S̄, the desired reference point of the leaning controller [m].
        estimate_ok: False while the estimate is missing for longer than the timeout.
        status: "ok", "estimate timeout", "stepping disabled", "lateral cmd_vel clipped",
            "realigning" (a voluntary step back to the reset stance under way) or "turning"
            (a turn step on the spot under way) — a human-readable diagnostic.
        steps_taken: number of completed steps (Drop → Settle) since reset.
    """

    time: float
    state: GaitState
    stance_foot: Foot
    swing_foot: Foot
    com_position: FloatArray
    com_velocity: FloatArray
    left_foot: PoseSample
    right_foot: PoseSample
    reference_estimator: str
    reference_point: FloatArray
    tracking_point: FloatArray
    desired_reference: FloatArray
    estimate_ok: bool
    status: str
    steps_taken: int

    @property
    def state_name(self) -> str:
        """State string as written to GaitTargets.state (e.g. "Swing")."""
        return self.state.value

    def foot(self, foot: Foot) -> PoseSample:
        """Pose target of `foot` (LEFT or RIGHT)."""
        if foot is Foot.LEFT:
            return self.left_foot
        if foot is Foot.RIGHT:
            return self.right_foot
        raise ValueError(f"expected Foot.LEFT or Foot.RIGHT, got {foot!r}")

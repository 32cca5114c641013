"""Fall–catch–repeat gait (thesis chapter 3, section 4.3): splines, transitions, state machine.

The runner (`runner.run`) and the campaign (`campaign.main`) import the simulator lazily, so
importing this package needs neither MuJoCo scenes nor ROS.
"""

from balance_estimators._setup import require_setup

require_setup("balance-campaign")

from balance_estimators.gait.feet import Foot, FootState
from balance_estimators.gait.spline import PoseSample, PoseSpline, QuinticSpline, RotationSpline
from balance_estimators.gait.state_machine import (
    FootGeometry,
    GaitInputs,
    GaitParameters,
    GaitStateMachine,
    ReferenceSample,
)
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.gait.transitions import TransitionInputs, TransitionParameters

__all__ = [
    "Foot",
    "FootGeometry",
    "FootState",
    "GaitInputs",
    "GaitParameters",
    "GaitState",
    "GaitStateMachine",
    "GaitTargets",
    "PoseSample",
    "PoseSpline",
    "QuinticSpline",
    "ReferenceSample",
    "RotationSpline",
    "TransitionInputs",
    "TransitionParameters",
]

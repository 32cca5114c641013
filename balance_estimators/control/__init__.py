"""Whole-body control: prioritized differential IK and static feed-forward torques."""

from balance_estimators.control.feedforward import static_torques
from balance_estimators.control.whole_body_ik import (
    IkParameters,
    IkResult,
    IkStatus,
    IkTargets,
    WholeBodyIK,
    damped_pinv,
    prioritized_solve,
)

__all__ = [
    "IkParameters",
    "IkResult",
    "IkStatus",
    "IkTargets",
    "WholeBodyIK",
    "damped_pinv",
    "prioritized_solve",
    "static_torques",
]

"""ROS messages → the gait library's inputs, shared by ``gait_node`` and ``tracking_node``.

Each function reads an rclpy message by attribute (no rclpy import here) and returns the
library value, or raises :class:`~balance_estimators.errors.StateError` saying what was
expected, so the node can drop the message and count it:

* `robot_state`: sensor_msgs/JointState + nav_msgs/Odometry (twist in the child frame,
  REP 105) → Pinocchio (q, v), as ``estimator_node`` reads them.
* `contact_samples`: balance_msgs/FootContacts → `FootContactSample` per foot (normal force
  = the world-z component of the foot's contact force, flat ground) and the overall COP
  (force-weighted mean of the feet in contact, as the estimator and the simulator compute it).
* `reference_samples`: balance_msgs/BalanceEstimate → `ReferenceSample` per balance point.
* `gait_targets`: balance_msgs/GaitTargets → `GaitTargets` (the fields the message carries;
  ``desired_reference`` is the reference point, ``estimate_ok`` True, ``steps_taken`` 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import StateError
from balance_estimators.gait.feet import Foot
from balance_estimators.gait.spline import PoseSample
from balance_estimators.gait.state_machine import ReferenceSample
from balance_estimators.gait.targets import GaitState, GaitTargets
from balance_estimators.gait.tracking import FootContactSample
from balance_estimators.robot import Robot, RobotState, state_from_joint_state

__all__ = [
    "POINTS",
    "contact_samples",
    "gait_targets",
    "reference_samples",
    "robot_state",
    "vector",
]

FloatArray = NDArray[np.float64]
POINTS = ("icp", "dcm", "fpe3d", "gfpe", "sfpe")
_STATES = {s.value: s for s in GaitState}


def vector(msg: Any, what: str) -> FloatArray:
    """(x, y, z) of a Point/Vector3 as a finite array; StateError naming ``what`` otherwise."""
    a = np.array([msg.x, msg.y, msg.z], dtype=float)
    if not np.all(np.isfinite(a)):
        raise StateError(f"{what} must be finite; got {a.tolist()}")
    return a


def robot_state(robot: Robot, joints: Any, odom: Any) -> RobotState:
    """Pinocchio (q, v) of a JointState and an Odometry (twist in the base frame)."""
    pose, tw = odom.pose.pose, odom.twist.twist
    return state_from_joint_state(
        robot,
        list(joints.name),
        joints.position,
        joints.velocity if len(joints.velocity) else None,
        (pose.position.x, pose.position.y, pose.position.z),
        (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w),
        (tw.linear.x, tw.linear.y, tw.linear.z),
        (tw.angular.x, tw.angular.y, tw.angular.z),
        twist_frame="local",
    )


def contact_samples(
    msg: Any, feet: Sequence[str]
) -> tuple[dict[Foot, FootContactSample], FloatArray | None]:
    """Per-foot contact of (left, right) ``feet`` body names and the overall COP (None: no load).

    A foot missing from the message counts as not in contact.
    """
    by_name = {f.name: f for f in msg.feet}
    out: dict[Foot, FootContactSample] = {}
    fz_sum, cop = 0.0, np.zeros(3)
    for foot, name in zip((Foot.LEFT, Foot.RIGHT), feet, strict=True):
        f = by_name.get(name)
        if f is None or not f.in_contact:
            out[foot] = FootContactSample(False, 0.0, np.zeros(3))
            continue
        fz = float(f.wrench.force.z)
        c = vector(f.cop, f'COP of foot "{name}"')
        if not np.isfinite(fz):
            raise StateError(f'contact force of foot "{name}" must be finite; got {fz}')
        out[foot] = FootContactSample(True, fz, c)
        fz_sum += max(fz, 0.0)
        cop += max(fz, 0.0) * c
    return out, (cop / fz_sum if fz_sum > 0.0 else None)


def reference_samples(msg: Any, names: Sequence[str] = POINTS) -> dict[str, ReferenceSample]:
    """Balance points of a BalanceEstimate; a non-finite point is an invalid sample."""
    out = {}
    for name in names:
        p = getattr(msg, name)
        point = np.array([p.point.x, p.point.y, p.point.z], dtype=float)
        finite = bool(np.all(np.isfinite(point)))
        out[name] = ReferenceSample(
            point if finite else np.zeros(3), bool(p.valid) and finite, bool(p.step_needed)
        )
    return out


def _rotation(q: Any, what: str) -> FloatArray:
    a = np.array([q.x, q.y, q.z, q.w], dtype=float)
    n = float(np.linalg.norm(a))
    if not (np.all(np.isfinite(a)) and 0.9 < n < 1.1):
        raise StateError(f"{what} must be a finite unit quaternion (x, y, z, w); got {a.tolist()}")
    x, y, z, w = a / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _pose(pose: Any, twist: Any, what: str) -> PoseSample:
    return PoseSample(
        position=vector(pose.position, f"{what} position"),
        rotation=_rotation(pose.orientation, f"{what} orientation"),
        linear_velocity=vector(twist.linear, f"{what} linear velocity"),
        angular_velocity=vector(twist.angular, f"{what} angular velocity"),
    )


def _foot(value: int, what: str) -> Foot:
    try:
        return Foot(int(value))
    except ValueError:
        raise StateError(f"{what} must be 0 (none), 1 (left) or 2 (right); got {value}") from None


def gait_targets(msg: Any, time: float) -> GaitTargets:
    """GaitTargets of a balance_msgs/GaitTargets message stamped ``time`` [s]."""
    state = _STATES.get(msg.state)
    if state is None:
        raise StateError(f'gait state must be one of {list(_STATES)}; got "{msg.state}"')
    reference = vector(msg.reference_point, "reference_point")
    stance, swing = _foot(msg.stance_foot, "stance_foot"), _foot(msg.swing_foot, "swing_foot")
    if swing is not Foot.NONE and swing is stance:
        raise StateError(f"swing_foot and stance_foot must differ; both are {swing.name.lower()}")
    return GaitTargets(
        time=time,
        state=state,
        stance_foot=stance,
        swing_foot=swing,
        com_position=vector(msg.com_position, "com_position"),
        com_velocity=vector(msg.com_velocity, "com_velocity"),
        left_foot=_pose(msg.left_foot, msg.left_foot_velocity, "left_foot"),
        right_foot=_pose(msg.right_foot, msg.right_foot_velocity, "right_foot"),
        reference_estimator=str(msg.reference_estimator),
        reference_point=reference,
        tracking_point=vector(msg.tracking_point, "tracking_point"),
        desired_reference=reference,
        estimate_ok=True,
        status="",
        steps_taken=0,
    )

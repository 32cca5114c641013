"""Messages from the simulation's, the estimator suite's and the gait's result objects.

Each function returns a plain mapping in the layout of its message type (see
:func:`~balance_estimators.bags.messages.build_message`), ready for
:meth:`BagRecorder.write`; :func:`record_sim_state` and friends write them under the
project's topic names. Frames: everything in ``world`` (z up); the odometry twist is in the
child frame (``pelvis``) as nav_msgs/Odometry defines it (REP 105).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from balance_estimators.bags.messages import ns_to_time
from balance_estimators.bags.recorder import TOPIC_TYPES, MessageSink

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult
    from balance_estimators.gait.targets import GaitTargets
    from balance_estimators.suite import BalanceEstimateResult, BalancePoint
    from sim_bridge.contacts import Contacts
    from sim_bridge.pushes import PushRecord
    from sim_bridge.sim import BaseState, JointStates, SimState

__all__ = [
    "ESTIMATOR_COLORS",
    "WORLD_FRAME",
    "balance_estimate_msg",
    "balance_markers_msg",
    "clock_msg",
    "foot_contacts_msg",
    "gait_targets_msg",
    "joint_state_msg",
    "odometry_msg",
    "push_messages",
    "record_estimate",
    "record_gait_targets",
    "record_push",
    "record_sim_state",
    "run_targets_messages",
    "stamp_ns",
]

WORLD_FRAME = "world"
ESTIMATOR_COLORS: dict[str, tuple[float, float, float]] = {
    "icp": (0.12, 0.47, 0.71),
    "dcm": (0.09, 0.75, 0.81),
    "fpe": (0.17, 0.63, 0.17),
    "fpe3d": (0.74, 0.74, 0.13),
    "gfpe": (0.58, 0.40, 0.74),
    "sfpe": (0.84, 0.15, 0.16),
}
"""Marker/plot colour (r, g, b) of each balance point; the Foxglove layout uses the same."""


def stamp_ns(t: float) -> int:
    """Simulation time (s) → stamp in ns, rounded to the nearest ns."""
    return round(t * 1e9)


def _xyz(v: ArrayLike) -> dict[str, float]:
    a = np.asarray(v, dtype=float).reshape(3)
    return {"x": float(a[0]), "y": float(a[1]), "z": float(a[2])}


def _header(stamp: int, frame: str = WORLD_FRAME) -> dict[str, Any]:
    return {"stamp": ns_to_time(stamp), "frame_id": frame}


def clock_msg(stamp: int) -> dict[str, Any]:
    """rosgraph_msgs/Clock at ``stamp`` ns."""
    return {"clock": ns_to_time(stamp)}


def joint_state_msg(joints: JointStates, stamp: int) -> dict[str, Any]:
    """sensor_msgs/JointState: names, positions (rad), velocities (rad/s), efforts (N·m)."""
    return {
        "header": _header(stamp, ""),
        "name": list(joints.names),
        "position": np.asarray(joints.positions, dtype=float),
        "velocity": np.asarray(joints.velocities, dtype=float),
        "effort": np.asarray(joints.efforts, dtype=float),
    }


def odometry_msg(base: BaseState, stamp: int, child_frame: str = "pelvis") -> dict[str, Any]:
    """nav_msgs/Odometry of the floating base: pose in ``world``, twist in ``child_frame``.

    The simulator's base linear velocity is in the world frame and its angular velocity in
    the body frame; Odometry wants both in the child (body) frame: ``Rᵀ v`` and ``ω``.
    """
    x, y, z, w = (float(c) for c in base.orientation_xyzw)
    return {
        "header": _header(stamp),
        "child_frame_id": child_frame,
        "pose": {
            "pose": {
                "position": _xyz(base.position),
                "orientation": {"x": x, "y": y, "z": z, "w": w},
            }
        },
        "twist": {
            "twist": {
                "linear": _xyz(base.linear_velocity_body),
                "angular": _xyz(base.angular_velocity),
            }
        },
    }


def foot_contacts_msg(contacts: Contacts, stamp: int) -> dict[str, Any]:
    """balance_msgs/FootContacts: per foot contact flag, wrench about its COP, COP (world).

    The simulator reports the torque about the sole centre ``r``; the message carries it
    about the COP ``P``: ``τ_P = τ_r + (r − P) × F``.
    """
    forces = np.asarray(contacts.forces, dtype=float)
    levers = np.asarray(contacts.references, dtype=float) - np.asarray(contacts.cops, dtype=float)
    torques = np.asarray(contacts.torques, dtype=float) + np.cross(levers, forces)
    feet = [
        {
            "name": name,
            "in_contact": bool(contacts.in_contact[k]),
            "wrench": {"force": _xyz(forces[k]), "torque": _xyz(torques[k])},
            "cop": _xyz(contacts.cops[k]),
        }
        for k, name in enumerate(contacts.names)
    ]
    return {"header": _header(stamp), "feet": feet}


def push_messages(push: PushRecord) -> list[tuple[int, dict[str, Any]]]:
    """geometry_msgs/WrenchStamped samples of one push: the force at its start, zero at its end.

    The force is constant over the push, so these two samples describe it exactly (the
    analysis holds each sample until the next; impulse = F · duration). Torque is left zero
    (the application point is not part of WrenchStamped).
    """
    start = stamp_ns(push.start_time)
    end = stamp_ns(push.start_time + push.duration)
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    return [
        (start, {"header": _header(start), "wrench": {"force": _xyz(push.force), "torque": zero}}),
        (end, {"header": _header(end), "wrench": {"force": zero, "torque": zero}}),
    ]


def _point_msg(p: BalancePoint) -> dict[str, Any]:
    return {
        "name": p.name,
        "point": _xyz(p.point),
        "valid": bool(p.valid),
        "step_needed": bool(p.step_needed),
        "status": int(p.status),
    }


def balance_estimate_msg(result: BalanceEstimateResult, stamp: int) -> dict[str, Any]:
    """balance_msgs/BalanceEstimate, field for field from the suite's result."""
    return {
        "header": _header(stamp),
        "com": _xyz(result.com),
        "com_velocity": _xyz(result.com_velocity),
        "angular_momentum": _xyz(result.angular_momentum),
        "average_angular_velocity": _xyz(result.average_angular_velocity),
        "cog": _xyz(result.cog),
        "cop": _xyz(result.cop),
        "cop_valid": bool(result.cop_valid),
        "support_polygon": {"points": [_xyz(v) for v in result.support_polygon]},
        "stance": int(result.stance),
        "anchor": _xyz(result.anchor),
        **{p.name: _point_msg(p) for p in result.points},
        "sfpe_energy": float(result.sfpe_energy),
        "sfpe_threshold": float(result.sfpe_threshold),
        "sfpe_alpha": float(result.sfpe_alpha),
        "compute_time": float(result.compute_time),
    }


def _marker(
    stamp: int,
    ns: str,
    marker_id: int,
    kind: int,
    color: Sequence[float],
    *,
    position: ArrayLike = (0.0, 0.0, 0.0),
    scale: Sequence[float] = (0.03, 0.03, 0.03),
    points: Iterable[ArrayLike] = (),
    text: str = "",
    alpha: float = 1.0,
) -> dict[str, Any]:
    return {
        "header": _header(stamp),
        "ns": ns,
        "id": marker_id,
        "type": kind,
        "action": 0,
        "pose": {"position": _xyz(position), "orientation": {"w": 1.0}},
        "scale": {"x": float(scale[0]), "y": float(scale[1]), "z": float(scale[2])},
        "color": {"r": color[0], "g": color[1], "b": color[2], "a": alpha},
        "lifetime": {"sec": 0, "nanosec": 200_000_000},
        "points": [_xyz(p) for p in points],
        "text": text,
    }


_SPHERE, _LINE_STRIP, _TEXT = 2, 4, 9


def balance_markers_msg(result: BalanceEstimateResult, stamp: int) -> dict[str, Any]:
    """visualization_msgs/MarkerArray: the six points (valid ones solid, invalid faint),
    a step-needed ring around each flagged point, the support polygon, COM, COG and COP."""
    markers: list[dict[str, Any]] = []
    for i, p in enumerate(result.points):
        color = ESTIMATOR_COLORS.get(p.name, (0.5, 0.5, 0.5))
        markers.append(
            _marker(
                stamp,
                "balance_points",
                i,
                _SPHERE,
                color,
                position=p.point,
                scale=(0.04, 0.04, 0.04),
                alpha=1.0 if p.valid else 0.25,
            )
        )
        markers.append(
            _marker(
                stamp,
                "labels",
                i,
                _TEXT,
                color,
                position=np.asarray(p.point, dtype=float) + np.array([0.0, 0.0, 0.06]),
                scale=(0.03, 0.03, 0.03),
                text=p.name.upper() + (" step!" if p.step_needed else ""),
            )
        )
    polygon = [np.asarray(v, dtype=float) for v in result.support_polygon]
    if polygon:
        markers.append(
            _marker(
                stamp,
                "support_polygon",
                0,
                _LINE_STRIP,
                (1.0, 0.6, 0.0),
                scale=(0.01, 0.0, 0.0),
                points=[*polygon, polygon[0]],
            )
        )
    for i, (name, point, color) in enumerate(
        (
            ("com", result.com, (0.2, 0.2, 0.2)),
            ("cog", result.cog, (0.5, 0.5, 0.5)),
            ("cop", result.cop, (0.0, 0.0, 0.0)),
        )
    ):
        markers.append(
            _marker(stamp, name, i, _SPHERE, color, position=point, scale=(0.05, 0.05, 0.05))
        )
    return {"markers": markers}


def _pose(sample: Any) -> dict[str, Any]:
    x, y, z, w = (float(c) for c in sample.quaternion_xyzw)
    return {"position": _xyz(sample.position), "orientation": {"x": x, "y": y, "z": z, "w": w}}


def _twist(sample: Any) -> dict[str, Any]:
    return {"linear": _xyz(sample.linear_velocity), "angular": _xyz(sample.angular_velocity)}


def gait_targets_msg(targets: GaitTargets, stamp: int) -> dict[str, Any]:
    """balance_msgs/GaitTargets from the gait state machine's per-tick targets."""
    return {
        "header": _header(stamp),
        "state": targets.state_name,
        "stance_foot": int(targets.stance_foot),
        "swing_foot": int(targets.swing_foot),
        "com_position": _xyz(targets.com_position),
        "com_velocity": _xyz(targets.com_velocity),
        "left_foot": _pose(targets.left_foot),
        "left_foot_velocity": _twist(targets.left_foot),
        "right_foot": _pose(targets.right_foot),
        "right_foot_velocity": _twist(targets.right_foot),
        "reference_estimator": targets.reference_estimator,
        "reference_point": _xyz(targets.reference_point),
        "tracking_point": _xyz(targets.tracking_point),
    }


# -- recording helpers -------------------------------------------------------------------
def record_sim_state(recorder: MessageSink, state: SimState, *, clock: bool = True) -> int:
    """Record ``/clock``, ``/joint_states``, ``/base_odom`` and ``/foot_contacts`` of one
    simulation state, all stamped with its simulation time; returns the stamp (ns)."""
    stamp = stamp_ns(state.time)
    if clock:
        recorder.write("/clock", TOPIC_TYPES["/clock"], stamp, clock_msg(stamp))
    recorder.write(
        "/joint_states", TOPIC_TYPES["/joint_states"], stamp, joint_state_msg(state.joints, stamp)
    )
    recorder.write("/base_odom", TOPIC_TYPES["/base_odom"], stamp, odometry_msg(state.base, stamp))
    recorder.write(
        "/foot_contacts",
        TOPIC_TYPES["/foot_contacts"],
        stamp,
        foot_contacts_msg(state.contacts, stamp),
    )
    return stamp


def record_push(recorder: MessageSink, push: PushRecord) -> None:
    """Record a push on ``/sim/push`` (start and end samples, see :func:`push_messages`).

    Bags are written in time order by convention but MCAP does not require it: calling
    this when the push is accepted is fine.
    """
    for stamp, msg in push_messages(push):
        recorder.write("/sim/push", TOPIC_TYPES["/sim/push"], stamp, msg)


def record_estimate(
    recorder: MessageSink, result: BalanceEstimateResult, stamp: int, *, markers: bool = True
) -> None:
    """Record ``/balance/estimate`` (and ``/balance/markers``) of one suite result."""
    recorder.write(
        "/balance/estimate",
        TOPIC_TYPES["/balance/estimate"],
        stamp,
        balance_estimate_msg(result, stamp),
    )
    if markers:
        recorder.write(
            "/balance/markers",
            TOPIC_TYPES["/balance/markers"],
            stamp,
            balance_markers_msg(result, stamp),
        )


def record_gait_targets(recorder: MessageSink, targets: GaitTargets, stamp: int) -> None:
    """Record ``/gait/targets``."""
    recorder.write(
        "/gait/targets", TOPIC_TYPES["/gait/targets"], stamp, gait_targets_msg(targets, stamp)
    )


_SINGLE_SUPPORT = {"Push", "Lift", "Swing", "Drop"}
_FOOT_VALUE = {"left": 1, "right": 2}


def run_targets_messages(result: RunResult) -> list[tuple[int, dict[str, Any]]]:
    """balance_msgs/GaitTargets per control tick of a gait runner's ``RunResult``.

    The runner's result keeps, per tick, the state, the stance foot, the COM target, the
    filtered reference point and the tracking point; those fields are filled. The foot pose
    targets are not part of ``RunResult`` and stay at their defaults (zero pose).
    """
    out = []
    for k, t in enumerate(result.time):
        stamp = stamp_ns(float(t))
        state = result.states[k]
        stance = _FOOT_VALUE.get(result.stance[k], 0)
        swing = (3 - stance) if stance and state in _SINGLE_SUPPORT else 0
        out.append(
            (
                stamp,
                {
                    "header": _header(stamp),
                    "state": state,
                    "stance_foot": stance,
                    "swing_foot": swing,
                    "com_position": _xyz(result.com_target[k]),
                    "reference_estimator": result.scenario.reference,
                    "reference_point": _xyz(result.points["reference"][k]),
                    "tracking_point": _xyz(result.tracking_point[k]),
                },
            )
        )
    return out

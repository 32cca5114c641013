"""A recorded run as time-aligned arrays: joint states, base odometry, foot contacts, pushes.

:func:`load_recording` reads the state topics of a bag (``/joint_states``,
``/base_odom``, ``/foot_contacts``; ``/sim/push`` when the simulator recorded it) and
aligns them on the joint-state stamps: odometry and contacts are taken from the latest
message at or before each joint state (zero-order hold; the simulator stamps all three
identically, so this is an exact match there). Stamps are the messages' header stamps, or
the bag's log times when headers are unstamped.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from balance_estimators.bags.columnar import decode_columns
from balance_estimators.bags.errors import MissingTopicError
from balance_estimators.bags.messages import deserialize
from balance_estimators.bags.reader import BagReader
from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.typestore import balance_typestore, type_hash

__all__ = ["STATE_TOPICS", "PushSamples", "Recording", "load_recording"]

FloatArray = NDArray[np.float64]
STATE_TOPICS = ("/joint_states", "/base_odom", "/foot_contacts")
_OPTIONAL_TOPICS = ("/sim/push",)
_XYZ = ("x", "y", "z")


@dataclass(frozen=True)
class PushSamples:
    """The ``/sim/push`` stream: applied external force/torque samples, world frame.

    Attributes:
        stamps_ns: sample stamps, ns (M,).
        force: N (M, 3); a zero sample ends a push.
        torque: N·m (M, 3).
    """

    stamps_ns: NDArray[np.int64]
    force: FloatArray
    torque: FloatArray


@dataclass(frozen=True)
class Recording:
    """Robot states of a bag, one row per ``/joint_states`` message (SI units, world frame).

    Attributes:
        path: the bag.
        stamps_ns: state stamps, ns (N,).
        joint_names: names of ``joint_positions`` columns.
        joint_positions, joint_velocities: rad or m, rad/s or m/s (N, nj).
        base_position: root position, m (N, 3).
        base_orientation: root orientation quaternion (x, y, z, w) (N, 4).
        base_linear_velocity, base_angular_velocity: root twist in the root (child) frame,
            as nav_msgs/Odometry defines it, m/s and rad/s (N, 3).
        foot_names: names of the foot columns.
        in_contact: (N, nf) bool.
        contact_force, contact_torque: contact wrench on each foot about its COP, world
            frame, N and N·m (N, nf, 3).
        cop: per-foot centre of pressure, m (N, nf, 3).
        pushes: the ``/sim/push`` samples, or None when the bag has no such topic.
        custom_data: ``metadata.yaml`` custom data (e.g. ``robot_model``).
        problems: what could not be read, one sentence each.
    """

    path: Path
    stamps_ns: NDArray[np.int64]
    joint_names: tuple[str, ...]
    joint_positions: FloatArray
    joint_velocities: FloatArray
    base_position: FloatArray
    base_orientation: FloatArray
    base_linear_velocity: FloatArray
    base_angular_velocity: FloatArray
    foot_names: tuple[str, ...]
    in_contact: NDArray[np.bool_]
    contact_force: FloatArray
    contact_torque: FloatArray
    cop: FloatArray
    pushes: PushSamples | None
    custom_data: dict[str, str] = field(default_factory=dict)
    problems: tuple[str, ...] = ()

    def __len__(self) -> int:
        """Number of states."""
        return int(self.stamps_ns.shape[0])

    @property
    def t(self) -> FloatArray:
        """State times in s since the first state."""
        if len(self) == 0:
            return np.zeros(0)
        return (self.stamps_ns - self.stamps_ns[0]).astype(float) * 1e-9

    @property
    def t0_ns(self) -> int:
        """Stamp of the first state, ns (0 for an empty recording)."""
        return int(self.stamps_ns[0]) if len(self) else 0


def _stamps(columns: dict[str, NDArray[Any]], log_times: NDArray[np.int64]) -> NDArray[np.int64]:
    header = columns["header.stamp.sec"].astype(np.int64) * 1_000_000_000 + columns[
        "header.stamp.nanosec"
    ].astype(np.int64)
    return header if np.any(header != 0) else log_times


def _get(msg: Any, path: str) -> Any:
    value = msg
    for part in path.split("."):
        name, _, index = part.partition("[")
        value = getattr(value, name)
        if index:
            value = value[int(index[:-1])]
    return value


def _by_name_fallback(
    names: Sequence[str], field_prefix: str, paths: Sequence[str]
) -> Callable[[Any], dict[str, Any]]:
    """Map a message whose name order differs onto the first message's order."""

    def fallback(msg: Any) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for path in paths:
            if path.startswith("header."):
                out[path] = _get(msg, path)
        if field_prefix == "joint":  # a joint it lacks: NaN (the caller drops the state)
            order = {name: i for i, name in enumerate(msg.name)}
            idx = np.array([order.get(n, -1) for n in names], dtype=np.int64)
            for path in paths:
                if not path.startswith("header."):
                    values = np.asarray(getattr(msg, path), dtype=float)
                    if not values.size:
                        out[path] = np.zeros(len(names))
                        continue
                    have = (idx >= 0) & (idx < values.size)
                    column = np.full(len(names), np.nan)
                    column[have] = values[idx[have]]
                    out[path] = column
            return out
        feet = {foot.name: foot for foot in msg.feet}
        for path in paths:
            if path.startswith("feet["):
                i = int(path[5 : path.index("]")])
                foot = feet.get(names[i])
                rest = path[path.index("]") + 2 :]
                out[path] = _get(foot, rest) if foot is not None else 0
        return out

    return fallback


def load_recording(
    path: str | Path,
    *,
    progress: bool = False,
    require: Sequence[str] = STATE_TOPICS,
) -> Recording:
    """Read a bag's robot states (and pushes) into a :class:`Recording`.

    Args:
        path: bag directory or ``.mcap`` file.
        progress: show a tqdm progress bar (bytes of MCAP read).
        require: topics without which there is no state (default: the three state topics).

    Raises:
        BagFormatError: nothing in the bag was readable.
        MissingTopicError: a required topic has no readable message; the message names the
            bag, the missing topics and what the bag does hold.
    """
    store = balance_typestore()
    reader = BagReader(path)
    wanted = (*STATE_TOPICS, *_OPTIONAL_TOPICS)
    total = sum(f.stat().st_size for f in reader.files if f.exists())
    with tqdm(
        total=total,
        unit="B",
        unit_scale=True,
        desc=f"reading {reader.path.name}",
        disable=not progress,
        leave=False,
    ) as bar:
        reader.progress = bar.update
        collected = reader.collect_raw(wanted)
    payloads = {topic: collected[topic][1] for topic in wanted}
    log_times = {topic: collected[topic][0] for topic in wanted}
    for topic in wanted:  # another type, or another definition of it: not usable here
        have = reader.topics.get(topic)
        if have is not None and (have.msgtype != TOPIC_TYPES[topic] or have.foreign):
            payloads[topic], log_times[topic] = [], []
    problems = list(reader.problems)
    for topic, have in reader.topics.items():
        expected = TOPIC_TYPES.get(topic)
        if topic in wanted and expected is not None and have.msgtype != expected:
            problems.append(
                f"{reader.path}: topic {topic!r} has type {have.msgtype}, expected {expected}; "
                "ignored"
            )
        elif topic in wanted and have.foreign:
            problems.append(
                f"{reader.path}: topic {topic!r} was recorded with another definition of "
                f"{have.msgtype} (type hash {have.type_hash}, this project's "
                f"{type_hash(have.msgtype)}); ignored"
            )
    if missing := [t for t in require if not payloads[t]]:
        present = {name: info.msgtype for name, info in reader.topics.items()}
        msg = (
            f"bag {str(reader.path)!r} has no readable messages on {missing}; it holds "
            f"{present or 'no topics'}" + (f" ({'; '.join(problems)})" if problems else "")
        )
        raise MissingTopicError(msg)

    # -- joint states --------------------------------------------------------------------
    js_type = TOPIC_TYPES["/joint_states"]
    first_js: Any = deserialize(store, payloads["/joint_states"][0], js_type)
    joint_names = tuple(first_js.name)
    js_paths = ["header.stamp.sec", "header.stamp.nanosec", "position", "velocity"]
    if len(first_js.velocity) != len(joint_names):
        js_paths.remove("velocity")
        problems.append(f"{reader.path}: /joint_states has no velocities; zeros assumed")
    js = decode_columns(
        store,
        js_type,
        payloads["/joint_states"],
        js_paths,
        _by_name_fallback(joint_names, "joint", js_paths),
    )
    stamps = _stamps(js, np.asarray(log_times["/joint_states"], dtype=np.int64))
    positions = np.asarray(js["position"], dtype=float)
    velocities = (
        np.asarray(js["velocity"], dtype=float) if "velocity" in js else np.zeros_like(positions)
    )
    usable = np.isfinite(positions).all(axis=1) & np.isfinite(velocities).all(axis=1)
    if not usable.all():
        problems.append(
            f"{reader.path}: {int((~usable).sum())} of {usable.size} joint states lack some of "
            f"the first one's joints or hold non-finite values; skipped"
        )
        stamps, positions, velocities = stamps[usable], positions[usable], velocities[usable]

    # -- base odometry -------------------------------------------------------------------
    od_paths = [
        "header.stamp.sec",
        "header.stamp.nanosec",
        *(f"pose.pose.position.{a}" for a in _XYZ),
        *(f"pose.pose.orientation.{a}" for a in (*_XYZ, "w")),
        *(f"twist.twist.linear.{a}" for a in _XYZ),
        *(f"twist.twist.angular.{a}" for a in _XYZ),
    ]
    od = decode_columns(
        store,
        TOPIC_TYPES["/base_odom"],
        payloads["/base_odom"],
        od_paths,
        lambda m: {p: _get(m, p) for p in od_paths},
    )
    od_stamps = _stamps(od, np.asarray(log_times["/base_odom"], dtype=np.int64))

    def stack(columns: dict[str, NDArray[Any]], prefix: str, axes: Sequence[str]) -> FloatArray:
        return np.stack([np.asarray(columns[f"{prefix}{a}"], dtype=float) for a in axes], axis=-1)

    # -- foot contacts -------------------------------------------------------------------
    fc_type = TOPIC_TYPES["/foot_contacts"]
    first_fc: Any = deserialize(store, payloads["/foot_contacts"][0], fc_type)
    foot_names = tuple(foot.name for foot in first_fc.feet)
    fc_paths = ["header.stamp.sec", "header.stamp.nanosec"]
    for i in range(len(foot_names)):
        fc_paths.append(f"feet[{i}].in_contact")
        fc_paths += [f"feet[{i}].wrench.force.{a}" for a in _XYZ]
        fc_paths += [f"feet[{i}].wrench.torque.{a}" for a in _XYZ]
        fc_paths += [f"feet[{i}].cop.{a}" for a in _XYZ]
    fc = decode_columns(
        store,
        fc_type,
        payloads["/foot_contacts"],
        fc_paths,
        _by_name_fallback(foot_names, "foot", fc_paths),
    )
    fc_stamps = _stamps(fc, np.asarray(log_times["/foot_contacts"], dtype=np.int64))

    # -- align on joint-state stamps (zero-order hold) -------------------------------------
    order = np.argsort(stamps, kind="stable")
    stamps = stamps[order]
    positions, velocities = positions[order], velocities[order]
    od_order = np.argsort(od_stamps, kind="stable")
    fc_order = np.argsort(fc_stamps, kind="stable")
    od_idx = np.searchsorted(od_stamps[od_order], stamps, side="right") - 1
    fc_idx = np.searchsorted(fc_stamps[fc_order], stamps, side="right") - 1
    keep = (od_idx >= 0) & (fc_idx >= 0)
    if not keep.all():
        problems.append(
            f"{reader.path}: {int((~keep).sum())} joint states precede the first odometry or "
            "contact message; skipped"
        )
    od_rows = od_order[od_idx[keep]]
    fc_rows = fc_order[fc_idx[keep]]
    stamps = stamps[keep]
    nf = len(foot_names)
    in_contact = np.zeros((stamps.size, nf), dtype=bool)
    force = np.zeros((stamps.size, nf, 3))
    torque = np.zeros((stamps.size, nf, 3))
    cop = np.zeros((stamps.size, nf, 3))
    for i in range(nf):
        in_contact[:, i] = np.asarray(fc[f"feet[{i}].in_contact"], dtype=bool)[fc_rows]
        force[:, i] = stack(fc, f"feet[{i}].wrench.force.", _XYZ)[fc_rows]
        torque[:, i] = stack(fc, f"feet[{i}].wrench.torque.", _XYZ)[fc_rows]
        cop[:, i] = stack(fc, f"feet[{i}].cop.", _XYZ)[fc_rows]

    # -- pushes (simulator ground truth) -------------------------------------------------
    pushes = None
    if payloads["/sim/push"]:
        pu_paths = [
            "header.stamp.sec",
            "header.stamp.nanosec",
            *(f"wrench.force.{a}" for a in _XYZ),
            *(f"wrench.torque.{a}" for a in _XYZ),
        ]
        pu = decode_columns(
            store,
            TOPIC_TYPES["/sim/push"],
            payloads["/sim/push"],
            pu_paths,
            lambda m: {p: _get(m, p) for p in pu_paths},
        )
        pu_stamps = _stamps(pu, np.asarray(log_times["/sim/push"], dtype=np.int64))
        pu_order = np.argsort(pu_stamps, kind="stable")
        pushes = PushSamples(
            stamps_ns=pu_stamps[pu_order],
            force=stack(pu, "wrench.force.", _XYZ)[pu_order],
            torque=stack(pu, "wrench.torque.", _XYZ)[pu_order],
        )

    return Recording(
        path=reader.path,
        stamps_ns=stamps,
        joint_names=joint_names,
        joint_positions=positions[keep],
        joint_velocities=velocities[keep],
        base_position=stack(od, "pose.pose.position.", _XYZ)[od_rows],
        base_orientation=stack(od, "pose.pose.orientation.", (*_XYZ, "w"))[od_rows],
        base_linear_velocity=stack(od, "twist.twist.linear.", _XYZ)[od_rows],
        base_angular_velocity=stack(od, "twist.twist.angular.", _XYZ)[od_rows],
        foot_names=foot_names,
        in_contact=in_contact,
        contact_force=force,
        contact_torque=torque,
        cop=cop,
        pushes=pushes,
        custom_data=reader.custom_data,
        problems=tuple(problems),
    )

"""In-process bag recorder: Python callers and ROS nodes record into the same writer.

The simulation runner and demos call :meth:`BagRecorder.write` with message objects or
plain mappings, without DDS. A ROS recorder node subscribes with ``raw=True`` and forwards
the serialized CDR bytes unchanged through :meth:`BagRecorder.write_raw`, so both paths
produce identical bags.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from rosbags.interfaces import Qos

from balance_estimators._closing import Closing
from balance_estimators.bags.errors import BagError
from balance_estimators.bags.writer import BagWriter, TopicInfo

__all__ = ["TOPIC_TYPES", "BagRecorder", "MessageSink", "OrderedBuffer"]

TOPIC_TYPES: dict[str, str] = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/base_odom": "nav_msgs/msg/Odometry",
    "/foot_contacts": "balance_msgs/msg/FootContacts",
    "/balance/estimate": "balance_msgs/msg/BalanceEstimate",
    "/balance/estimate_walking": "balance_msgs/msg/BalanceEstimate",
    "/sim/push": "geometry_msgs/msg/WrenchStamped",
    "/gait/targets": "balance_msgs/msg/GaitTargets",
    "/balance/markers": "visualization_msgs/msg/MarkerArray",
    "/clock": "rosgraph_msgs/msg/Clock",
}
"""The project's recorded topics and their message types (the design's node graph)."""


class MessageSink(Protocol):
    """Anything messages can be recorded into (a :class:`BagRecorder`, an :class:`OrderedBuffer`)."""

    def write(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        """Record one message."""


class OrderedBuffer:
    """Collects messages and writes them into a recorder sorted by stamp.

    For producers that learn about some messages late (e.g. a controller's targets known
    only after a run): rosbag2 and Foxglove read bags in log-time order, so keeping the file
    in that order is the safe choice. Equal stamps keep their arrival order.
    """

    def __init__(self) -> None:
        self._items: list[tuple[int, int, str, str, Any]] = []

    def __len__(self) -> int:
        """Number of buffered messages."""
        return len(self._items)

    def write(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        """Buffer one message."""
        self._items.append((int(stamp_ns), len(self._items), topic, msgtype, msg))

    def flush(self, recorder: MessageSink) -> None:
        """Write every buffered message into ``recorder`` in stamp order, then forget them."""
        for stamp, _, topic, msgtype, msg in sorted(self._items, key=lambda i: (i[0], i[1])):
            recorder.write(topic, msgtype, stamp, msg)
        self._items.clear()


class BagRecorder(Closing):
    """Record messages into a new rosbag2 MCAP bag directory; a context manager.

    The bag is created and opened by the constructor. A topic is added on its first write,
    with the project's offered QoS (:mod:`balance_estimators.bags.qos`) unless ``qos``
    overrides it, or beforehand by :meth:`add_topic` with the profiles its publishers
    offered (what a live recorder learns from discovery).

    Args:
        path: bag directory to create (must not exist).
        custom_data: ``custom_data`` entries of ``metadata.yaml`` (e.g. the robot model).
        qos: per-topic offered QoS overrides.
        compression: zstd chunk compression (default on).

    Raises:
        BagError: the directory exists or cannot be created.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        custom_data: Mapping[str, str] | None = None,
        qos: Mapping[str, Sequence[Qos]] | None = None,
        compression: bool = True,
    ) -> None:
        self._qos = dict(qos or {})
        self._writer = BagWriter(path, custom_data=custom_data, compression=compression).open()

    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._writer.path

    @property
    def mcap_path(self) -> Path:
        """The bag's single MCAP file (``<name>_0.mcap``)."""
        return self._writer.mcap_path

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topics recorded so far, with their message counts."""
        return self._writer.topics

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one ``custom_data`` entry of ``metadata.yaml``."""
        self._writer.set_custom_data(key, value)

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] | None = None) -> TopicInfo:
        """Register ``topic`` before its first message, with the QoS its publishers offered.

        What a live recorder calls once discovery has reported the publishers: the profiles
        go into the MCAP channel's ``offered_qos_profiles`` metadata and ``metadata.yaml``,
        so ``ros2 bag play`` offers the same. Adding a topic again with the same type returns
        it unchanged (the first profiles stay).

        Args:
            topic: absolute topic name.
            msgtype: full type name, e.g. ``"sensor_msgs/msg/JointState"``.
            qos: offered profiles (one per publisher); default: the constructor's ``qos``
                entry for the topic, else the project's profile
                (:func:`~balance_estimators.bags.qos.qos_for_topic`).

        Raises:
            BagError: a project topic with another type than :data:`TOPIC_TYPES` says, a topic
                added before with another type, or a type not in the typestore.
        """
        expected = TOPIC_TYPES.get(topic)
        if expected is not None and expected != msgtype:
            msg = f"topic {topic!r} carries {expected} in this project, not {msgtype}"
            raise BagError(msg)
        return self._writer.add_topic(
            topic, msgtype, qos if qos is not None else self._qos.get(topic)
        )

    def _ensure_topic(self, topic: str, msgtype: str) -> None:
        """Add ``topic`` with the default profiles on its first message (the writer refuses
        a later message of another type)."""
        if topic not in self._writer.topics:
            self.add_topic(topic, msgtype)

    def write(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        """Record one message (a typestore message or a mapping of its fields).

        Args:
            topic: absolute topic name.
            msgtype: full type name, e.g. ``"nav_msgs/msg/Odometry"``.
            stamp_ns: receive/log time in nanoseconds (sim time for simulated runs).
            msg: the message, or a mapping built with ``build_message``'s conventions.
        """
        self._ensure_topic(topic, msgtype)
        self._writer.write(topic, msgtype, stamp_ns, msg)

    def write_raw(
        self, topic: str, msgtype: str, stamp_ns: int, cdr: bytes | bytearray | memoryview
    ) -> None:
        """Record one serialized CDR message unchanged (a raw ROS subscription's payload)."""
        self._ensure_topic(topic, msgtype)
        self._writer.write_raw(topic, msgtype, stamp_ns, cdr)

    def close(self) -> None:
        """Finish the MCAP file and write ``metadata.yaml`` (idempotent)."""
        self._writer.close()

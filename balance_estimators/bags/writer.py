"""Write MCAP bags in rosbag2's layout (Jazzy, metadata version 9).

A bag is a directory ``<name>/`` holding ``metadata.yaml`` and ``<name>_0.mcap``, as
``ros2 bag record -s mcap`` leaves it. The MCAP file has the ``ros2`` profile, one
``ros2msg`` schema per type (the full concatenated definition, see
:func:`~balance_estimators.bags.typestore.message_definition`), one ``cdr`` channel per
topic with ``offered_qos_profiles`` and ``topic_type_hash`` channel metadata, zstd-compressed
chunks, message indexes, statistics and a ``rosbag2`` metadata record carrying the same
metadata as ``metadata.yaml`` (what rosbag2_storage_mcap writes). Chunk compression is a
storage option, so ``metadata.yaml`` says ``compression_mode: ''`` — rosbag2 does the same
for ``--storage-config-file`` zstd chunks.

rosbags' own ``rosbag2.Writer`` names the file ``<name>.mcap`` and writes
``ros_distro: rosbags``; this writer uses the ``mcap`` library directly to match rosbag2.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import IO, Any, Self

import yaml
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import Qos

from balance_estimators._closing import Closing
from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import build_message
from balance_estimators.bags.qos import qos_for_topic, qos_metadata_list, qos_metadata_string
from balance_estimators.bags.typestore import balance_typestore, message_definition, type_hash

__all__ = [
    "CHUNK_SIZE",
    "METADATA_VERSION",
    "ROS_DISTRO",
    "BagWriter",
    "TopicInfo",
]

METADATA_VERSION = 9
"""rosbag2 metadata version written: 9 is Jazzy's (QoS policies serialized by name)."""
ROS_DISTRO = "jazzy"
CHUNK_SIZE = 768 * 1024
"""Uncompressed chunk size, bytes: the MCAP C++ writer's default that rosbag2 uses."""


@dataclass
class TopicInfo:
    """One topic of a bag being written: its MCAP channel and message count."""

    topic: str
    msgtype: str
    channel_id: int
    type_hash: str
    qos: tuple[Qos, ...]
    count: int = 0


@dataclass
class _Span:
    start: int = 2**63 - 1
    end: int = 0
    count: int = 0

    def add(self, stamp_ns: int) -> None:
        self.start = min(self.start, stamp_ns)
        self.end = max(self.end, stamp_ns)
        self.count += 1

    @property
    def starting(self) -> int:
        return self.start if self.count else 0

    @property
    def duration(self) -> int:
        return self.end - self.start if self.count else 0


@dataclass
class _State:
    stream: IO[bytes]
    mcap: Writer
    schemas: dict[str, int] = field(default_factory=dict)
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    span: _Span = field(default_factory=_Span)


class BagWriter(Closing):
    """Write a rosbag2 MCAP bag directory; a context manager.

    Example::

        with BagWriter("out/push_bag") as bag:
            bag.add_topic("/clock", "rosgraph_msgs/msg/Clock")
            bag.write("/clock", 1_000_000, {"clock": 1_000_000})

    Args:
        path: bag directory to create (must not exist; its parent is created).
        custom_data: ``custom_data`` entries of ``metadata.yaml`` (str → str).
        compression: ``True`` for zstd chunk compression (default), ``False`` for none.
        chunk_size: uncompressed bytes per chunk.

    Raises:
        BagError: the directory exists already, or cannot be created.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        custom_data: Mapping[str, str] | None = None,
        compression: bool = True,
        chunk_size: int = CHUNK_SIZE,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            msg = f"bag {str(self.path)!r} exists already; the writer only creates new bags"
            raise BagError(msg)
        self.mcap_path = self.path / f"{self.path.name}_0.mcap"
        # Always a non-empty map: rosbag2 decodes custom_data as a map (a null fails).
        self.custom_data: dict[str, str] = {"recorded_by": "balance_estimation"}
        for key, value in (custom_data or {}).items():
            self.set_custom_data(key, value)
        self._compression = CompressionType.ZSTD if compression else CompressionType.NONE
        self._chunk_size = chunk_size
        self._state: _State | None = None
        self._closed = False
        self._store = balance_typestore()

    # -- lifecycle -----------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the directory and start the MCAP file (called by ``__enter__``)."""
        if self._state is not None or self._closed:
            msg = f"bag {str(self.path)!r} was already opened"
            raise BagError(msg)
        try:
            self.path.mkdir(parents=True)
            stream = self.mcap_path.open("xb")
        except OSError as err:
            msg = f"cannot create bag {str(self.path)!r}: {err}"
            raise BagError(msg) from None
        mcap = Writer(
            stream,
            chunk_size=self._chunk_size,
            compression=self._compression,
        )
        mcap.start(profile="ros2", library=f"balance_estimation mcap-{version('mcap')}")
        self._state = _State(stream=stream, mcap=mcap)
        return self

    def __enter__(self) -> Self:
        """Open the bag; leaving the block closes it (also on error, so everything written
        so far stays readable)."""
        self.open()
        return self

    @property
    def is_open(self) -> bool:
        """Whether messages can be written."""
        return self._state is not None

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one ``custom_data`` entry of ``metadata.yaml`` (before :meth:`close`)."""
        if not isinstance(key, str) or not isinstance(value, str):
            msg = f"custom_data must map str to str, got {key!r}: {value!r}"
            raise BagError(msg)
        self.custom_data[key] = value

    # -- topics --------------------------------------------------------------------------
    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topics added so far, by name."""
        return dict(self._require().topics)

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        qos: Sequence[Qos] | None = None,
    ) -> TopicInfo:
        """Register ``topic`` with type ``msgtype`` (idempotent for the same type).

        Args:
            topic: topic name, absolute (``/joint_states``).
            msgtype: full type name (``sensor_msgs/msg/JointState``).
            qos: offered QoS profiles; default :func:`~balance_estimators.bags.qos.qos_for_topic`.

        Raises:
            BagError: the topic exists with another type, or the type is unknown.
        """
        state = self._require()
        if not topic.startswith("/"):
            msg = f"topic {topic!r} must be absolute (start with '/')"
            raise BagError(msg)
        if (have := state.topics.get(topic)) is not None:
            if have.msgtype != msgtype:
                msg = f"topic {topic!r} was added as {have.msgtype}, cannot write {msgtype}"
                raise BagError(msg)
            return have
        if msgtype not in self._store.fielddefs:
            msg = f"message type {msgtype!r} (topic {topic!r}) is not in the typestore"
            raise BagError(msg)
        profiles = tuple(qos) if qos is not None else (qos_for_topic(topic),)
        schema_id = state.schemas.get(msgtype)
        if schema_id is None:
            schema_id = state.mcap.register_schema(
                name=msgtype,
                encoding="ros2msg",
                data=message_definition(msgtype).encode(),
            )
            state.schemas[msgtype] = schema_id
        digest = type_hash(msgtype)
        channel_id = state.mcap.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={
                "offered_qos_profiles": qos_metadata_string(profiles),
                "topic_type_hash": digest,
            },
        )
        info = TopicInfo(topic, msgtype, channel_id, digest, profiles)
        state.topics[topic] = info
        return info

    # -- messages ------------------------------------------------------------------------
    def write_raw(
        self,
        topic: str,
        msgtype: str,
        stamp_ns: int,
        cdr: bytes | bytearray | memoryview,
    ) -> None:
        """Write one already-serialized CDR message (what a ROS subscription hands over).

        The topic is added on first use. ``stamp_ns`` becomes both the MCAP log time and
        publish time (rosbag2 uses the receive time for both when publish time is unknown).
        """
        state = self._require()
        info = state.topics.get(topic) or self.add_topic(topic, msgtype)
        if info.msgtype != msgtype:
            msg = f"topic {topic!r} was added as {info.msgtype}, cannot write {msgtype}"
            raise BagError(msg)
        stamp = int(stamp_ns)
        if stamp < 0:
            msg = f"stamp {stamp} ns on {topic!r} is negative; rosbag2 stamps are ≥ 0"
            raise BagError(msg)
        state.mcap.add_message(
            channel_id=info.channel_id,
            log_time=stamp,
            data=bytes(cdr),
            publish_time=stamp,
            sequence=info.count,
        )
        info.count += 1
        state.span.add(stamp)

    def write(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        """Serialize ``msg`` (a message or a mapping, see ``build_message``) and write it."""
        message = build_message(msgtype, msg, self._store)
        self.write_raw(topic, msgtype, stamp_ns, self._store.serialize_cdr(message, msgtype))

    # -- metadata ------------------------------------------------------------------------
    def metadata(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping as it stands (written on close)."""
        state = self._require()
        span = state.span
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": span.duration},
            "starting_time": {"nanoseconds_since_epoch": span.starting},
            "message_count": span.count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": info.topic,
                        "type": info.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": qos_metadata_list(info.qos),
                        "type_description_hash": info.type_hash,
                    },
                    "message_count": info.count,
                }
                for info in state.topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.mcap_path.name],
            "files": [
                {
                    "path": self.mcap_path.name,
                    "starting_time": {"nanoseconds_since_epoch": span.starting},
                    "duration": {"nanoseconds": span.duration},
                    "message_count": span.count,
                }
            ],
            "custom_data": dict(self.custom_data),
            "ros_distro": ROS_DISTRO,
        }

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes) and write ``metadata.yaml``."""
        state = self._state
        if state is None:
            return
        info = self.metadata()
        try:
            state.mcap.add_metadata(
                "rosbag2",
                {
                    "serialized_metadata": yaml.safe_dump(info, sort_keys=False),
                    "ROS_DISTRO": ROS_DISTRO,
                },
            )
            state.mcap.finish()
        finally:
            with contextlib.suppress(OSError):
                state.stream.close()
            self._state = None
            self._closed = True
        text = yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False)
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(self.path / "metadata.yaml")

    def _require(self) -> _State:
        if self._state is None:
            what = "closed" if self._closed else "not opened"
            msg = f"bag {str(self.path)!r} is {what}; open it first (use it as a context manager)"
            raise BagError(msg)
        return self._state

"""ROS 2 node ``bag_recorder``: records the balance topics to an MCAP bag (rosbag2 layout).

Each configured topic is subscribed with ``raw=True`` as soon as a publisher of it is
discovered, and the serialized CDR bytes go unchanged into
:meth:`balance_estimators.bags.BagRecorder.write_raw` (no deserialization in the node).

QoS, as ``ros2 bag record`` adapts it: the subscription is reliable when every publisher
discovered for the topic is reliable (else best effort; a reliable reader would match no
best-effort writer), transient-local when every publisher is, with keep-last
``queue_depth`` (1 s at 1 kHz by default) so a writer stall of that length loses nothing.
The bag stores the publishers' offered profiles as discovery reports them (history
``unknown``, depth 0, as rosbag2 Jazzy does).

Stamps (``stamp``): ``receive`` (default, rosbag2's log time) is the middleware's reception
time of each message (system clock; the node's clock, i.e. /clock, with ``use_sim_time``);
``header`` is the message's own ``header.stamp`` (``clock`` for rosgraph_msgs/Clock) where the
type starts with one, the reception time otherwise. Header stamps make a fast-paced
simulation's bag replay in simulated time.

The bag ``<output_dir>/<bag_prefix>_<YYYY_MM_DD-HH_MM_SS>`` (start time of the node) is
created when the first topic is subscribed, so a recorder that saw nothing leaves no empty
bag behind. Messages are written by one background thread (callbacks only enqueue), and
the bag is closed — everything queued written, ``metadata.yaml`` finished — when the node
is destroyed (Ctrl-C, external shutdown). ``/diagnostics`` carries the messages received per
topic, those lost (middleware message-lost events) and the writer backlog.
"""

from __future__ import annotations

import importlib
import queue
import struct
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder
from balance_estimators.errors import ConfigError
from balance_estimators.nodes.common import (
    DiagnosticsCounter,
    ParamSpec,
    declare_parameters,
    load_defaults,
    log_up_when_spinning,
    require_ros,
    run_node,
)

__all__ = [
    "HEADER_TYPES",
    "PARAMS",
    "bag_directory",
    "header_stamp_ns",
    "main",
    "make_node",
    "message_class",
    "offered_qos",
]

NODE_NAME = "bag_recorder"
EXE = "bag_recorder"
PARAMS = [
    ParamSpec("output_dir", "directory in which bag directories are created", read_only=True),
    ParamSpec(
        "bag_prefix", "bag directory name: <bag_prefix>_<YYYY_MM_DD-HH_MM_SS>", read_only=True
    ),
    ParamSpec(
        "topics",
        "recorded topics (types from balance_estimators.bags.TOPIC_TYPES, else discovered)",
        read_only=True,
    ),
    ParamSpec("compression", "zstd chunk compression (MCAP storage option)", read_only=True),
    ParamSpec("robot_model", "written to metadata.yaml custom_data for balance-analyze"),
    ParamSpec(
        "stamp",
        "log time of a message: receive (reception time, rosbag2's) or header (header.stamp)",
        read_only=True,
        choices=("receive", "header"),
    ),
    ParamSpec(
        "queue_depth",
        "keep-last depth of each subscription, messages (1000 = 1 s at 1 kHz)",
        min=1,
        max=1_000_000,
        read_only=True,
    ),
    ParamSpec(
        "discovery_period",
        "how often publishers of not yet subscribed topics are looked for, s",
        min=0.01,
        max=60.0,
        read_only=True,
    ),
]

HEADER_TYPES = frozenset(
    {
        "sensor_msgs/msg/JointState",
        "nav_msgs/msg/Odometry",
        "geometry_msgs/msg/WrenchStamped",
        "balance_msgs/msg/FootContacts",
        "balance_msgs/msg/BalanceEstimate",
        "balance_msgs/msg/GaitTargets",
        "rosgraph_msgs/msg/Clock",
        "geometry_msgs/msg/PointStamped",
    }
)
"""Types whose first field is a ``builtin_interfaces/Time`` (``header.stamp`` or ``clock``)."""

_INFINITE_NS = 2**63 - 1


def bag_directory(output_dir: str | Path, prefix: str, start: float) -> Path:
    """``<output_dir>/<prefix>_<YYYY_MM_DD-HH_MM_SS>`` (local time), suffixed if it exists."""
    name = f"{prefix}_{time.strftime('%Y_%m_%d-%H_%M_%S', time.localtime(start))}"
    path = Path(output_dir) / name
    n = 1
    while path.exists():
        path = Path(output_dir) / f"{name}_{n}"
        n += 1
    return path


def header_stamp_ns(cdr: bytes) -> int | None:
    """The leading ``builtin_interfaces/Time`` of a CDR message, ns (None if unreadable).

    CDR starts with a 4-byte encapsulation header (byte 1: 0 big-, 1 little-endian), then
    the first field: ``int32 sec``, ``uint32 nanosec``.
    """
    if len(cdr) < 12 or cdr[1] not in (0, 1):
        return None
    sec, nanosec = struct.unpack_from("<iI" if cdr[1] == 1 else ">iI", cdr, 4)
    stamp = sec * 1_000_000_000 + nanosec
    return stamp if stamp >= 0 and nanosec < 1_000_000_000 else None


def _qos_time(duration: Any) -> QosTime:
    ns = int(duration.nanoseconds)
    ns = min(max(ns, 0), _INFINITE_NS)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def offered_qos(profile: Any) -> Qos:
    """A discovered publisher's rclpy ``QoSProfile`` as the rosbags ``Qos`` stored in the bag."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name`` (ImportError/AttributeError if not installed)."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class _BagThread(threading.Thread):
    """Owns an open :class:`BagRecorder`: registers topics and writes, in arrival order.

    Callbacks only put items on an unbounded queue, so a slow chunk compression never
    blocks the executor; :meth:`finish` writes what is queued and closes the bag. A message
    the bag refuses (:class:`BagError`) is skipped and its error kept; any other error (disk
    full, I/O error) stops the recording: the file can no longer be trusted, so what is
    already written is closed (metadata.yaml written) and later messages are counted in
    ``dropped``, not queued (``failed`` says why).
    """

    def __init__(self, recorder: BagRecorder) -> None:
        super().__init__(name="bag_writer", daemon=True)
        self.recorder = recorder
        self.path = recorder.path
        self.queue: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self.written: Counter[str] = Counter()
        self.dropped = 0
        self.failed: str | None = None
        self._errors: list[str] = []
        self._lock = threading.Lock()

    def add_topic(self, topic: str, msgtype: str, profiles: list[Qos]) -> None:
        """Register a topic with its offered QoS (before its first message)."""
        self.queue.put(("topic", topic, msgtype, profiles))

    def write(self, topic: str, msgtype: str, stamp_ns: int, cdr: bytes) -> None:
        """Queue one serialized message (counted as dropped once the recording stopped)."""
        if self.failed is not None:
            self._drop()
            return
        self.queue.put(("msg", topic, msgtype, stamp_ns, cdr))

    def _drop(self) -> None:
        with self._lock:  # from the callbacks' thread and from this one
            self.dropped += 1

    def take_errors(self) -> list[str]:
        """The errors since the last call (at most 100 kept between calls)."""
        with self._lock:
            errors, self._errors = self._errors, []
        return errors

    def _error(self, text: str) -> None:
        with self._lock:
            if len(self._errors) < 100:
                self._errors.append(text)

    def run(self) -> None:
        """Write queued items until :meth:`finish`; close the bag (at once on a failure, so
        what was written is a complete bag even if the node is killed later)."""
        try:
            while (item := self.queue.get()) is not None:
                if self.failed is not None:  # queued before the failure
                    if item[0] == "msg":
                        self._drop()
                    continue
                try:
                    if item[0] == "topic":
                        self.recorder.add_topic(item[1], item[2], item[3])
                    else:
                        self.recorder.write_raw(item[1], item[2], item[3], item[4])
                        self.written[item[1]] += 1
                except BagError as exc:
                    self._error(str(exc))
                except Exception as exc:  # disk full, I/O error: stop, keep what is written
                    self.failed = f"{type(exc).__name__}: {exc}"
                    if item[0] == "msg":
                        self._drop()
                    self._error(f"recording stopped: {self.failed}")
                    self._close()
        finally:
            self._close()

    def _close(self) -> None:
        try:
            self.recorder.close()
        except Exception as exc:
            self._error(f"closing the bag failed: {type(exc).__name__}: {exc}")

    def finish(self, timeout: float = 60.0) -> None:
        """Write everything queued, close the bag and wait for the thread."""
        self.queue.put(None)
        self.join(timeout)


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    class BagRecorderNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            p = declare_parameters(self, PARAMS, load_defaults(NODE_NAME, "recorder.yaml"))
            self.p = p
            self.start = time.time()
            self.wanted = [str(t) for t in p["topics"]]
            if p["stamp"] not in ("receive", "header"):
                raise ConfigError(f'stamp must be "receive" or "header"; got {p["stamp"]!r}')
            self.use_header = p["stamp"] == "header"
            self.sim_time = bool(self.get_parameter("use_sim_time").value)
            self.diag = DiagnosticsCounter(self, "recording")
            self.received: Counter[str] = Counter()
            self.subs: dict[str, Any] = {}
            self.bag: _BagThread | None = None
            self.timer = self.create_timer(p["discovery_period"], self.discover)
            up = (
                f"{NODE_NAME} up: recording {self.wanted} into "
                f"{Path(p['output_dir']) / (p['bag_prefix'] + '_<date>')} "
                f"(stamp {p['stamp']}, queue depth {p['queue_depth']})"
            )
            # logged from the first spin: Ctrl-C right after "up" then meets a spinning
            # executor (not one under construction, whose __del__ would print a traceback)
            log_up_when_spinning(self, up)

        def _open_bag(self) -> _BagThread:
            if self.bag is None:
                path = bag_directory(self.p["output_dir"], self.p["bag_prefix"], self.start)
                custom = {"robot_model": str(self.p["robot_model"])}
                try:
                    recorder = BagRecorder(
                        path, custom_data=custom, compression=bool(self.p["compression"])
                    )
                except BagError as exc:  # ends the node with one line and exit code 2
                    raise ConfigError(f"cannot record into {str(path)!r}: {exc}") from None
                self.bag = _BagThread(recorder)
                self.bag.start()
                self.diag.values["bag"] = str(path)
                self.get_logger().info(f"recording into {path}")
            return self.bag

        def discover(self) -> None:
            """Subscribe every wanted topic that now has publishers."""
            if self.bag is not None:
                self.diag.values["backlog"] = str(self.bag.queue.qsize())
                for err in self.bag.take_errors():
                    self.diag.count("write_error", f"bag write failed: {err}")
                if self.bag.failed is not None:
                    self.diag.values["recording"] = f"stopped: {self.bag.failed}"
                    self.diag.values["dropped_after_stop"] = str(self.bag.dropped)
            for topic in self.wanted:
                if topic in self.subs:
                    continue
                infos = self.get_publishers_info_by_topic(topic)
                if infos:
                    self.subscribe(topic, infos)

        def subscribe(self, topic: str, infos: list[Any]) -> None:
            msgtype = TOPIC_TYPES.get(topic, infos[0].topic_type)
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                self.subs[topic] = None
                self.diag.count("unsupported_type", f"{topic}: type {msgtype} is not installed")
                return
            profiles = [i.qos_profile for i in infos]
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in profiles)
            latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in profiles)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=int(self.p["queue_depth"]),
                reliability=ReliabilityPolicy.RELIABLE
                if reliable
                else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL
                if latched
                else DurabilityPolicy.VOLATILE,
            )
            bag = self._open_bag()
            bag.add_topic(topic, msgtype, [offered_qos(q) for q in profiles])
            events = SubscriptionEventCallbacks(message_lost=self._on_lost(topic))
            self.subs[topic] = self.create_subscription(
                cls,
                topic,
                self._on_message(topic, msgtype),
                qos,
                raw=True,
                event_callbacks=events,
            )
            self.received[topic] = 0
            self.diag.values[topic] = "0"
            self.get_logger().info(
                f"subscribed {topic} ({msgtype}, {len(infos)} publisher(s), "
                f"{'reliable' if reliable else 'best effort'})"
            )

        def _on_message(self, topic: str, msgtype: str) -> Any:
            header = self.use_header and msgtype in HEADER_TYPES
            bag = self.bag
            assert bag is not None
            received = self.received
            values = self.diag.values

            def callback(cdr: bytes, info: dict[str, Any]) -> None:
                stamp = header_stamp_ns(cdr) if header else None
                if stamp is None:
                    stamp = (
                        self.get_clock().now().nanoseconds
                        if self.sim_time
                        else int(info["received_timestamp"])
                    )
                bag.write(topic, msgtype, stamp, cdr)
                received[topic] += 1
                values[topic] = str(received[topic])

            return callback

        def _on_lost(self, topic: str) -> Any:
            def callback(event: Any) -> None:
                self.diag.counts[f"lost {topic}"] += int(event.total_count_change)
                self.get_logger().warning(
                    f"{topic}: {self.diag.counts[f'lost {topic}']} messages lost in the middleware",
                    throttle_duration_sec=5.0,
                )

            return callback

        def destroy_node(self) -> None:
            """Close the bag (everything received written, metadata.yaml) before going."""
            if self.bag is not None:
                self.bag.finish()
                total = sum(self.bag.written.values())
                self.get_logger().info(
                    f"bag closed: {self.bag.path} ({total} messages: {dict(self.bag.written)})"
                )
                for err in self.bag.take_errors():
                    self.get_logger().error(f"bag write failed: {err}")
                if self.bag.failed is not None:
                    self.get_logger().error(
                        f"the recording stopped early ({self.bag.failed}); "
                        f"{self.bag.dropped} messages after it were not recorded"
                    )
                self.bag = None
            super().destroy_node()

    return BagRecorderNode()


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation bag_recorder``)."""
    require_ros(EXE)
    return run_node(EXE, make_node)


if __name__ == "__main__":
    sys.exit(main())

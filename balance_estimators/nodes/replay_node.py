"""ROS 2 node ``bag_replay``: replays an MCAP bag with its original timing and /clock.

The pacing is the library's (:class:`balance_estimators.bags.BagReplay`): messages go out in
stamp (log-time) order, each at ``start + (stamp - first - start_offset) / rate`` on the
monotonic clock; ``/clock`` comes from the bag when it has one, else is generated at
``clock_rate`` Hz of bag time (``clock``: auto / always / never). The node creates one
publisher per topic and publishes the recorded CDR bytes unchanged (rclpy's
``Publisher.publish(bytes)`` sends serialized messages as they are), from a playback
thread while the executor spins.

QoS: every publisher is reliable, keep-last ``qos_depth``, volatile. A reliable writer
matches reliable *and* best-effort readers, so a node that subscribes reliably (like
``estimator_node``) receives a bag recorded from best-effort sensor streams; replaying the
recorded best-effort profile, as ``ros2 bag play`` does, would match nothing there.

Topics: ``topics`` selects (``["*"]`` = every topic of the bag); remapping is ROS's own:
``--ros-args -r /joint_states:=/replayed/joint_states`` (what ``ros2 bag play --remap``
passes to its player node).

Start and end: with ``wait_for_subscribers``, playback waits until every replayed topic
except /clock has a subscriber (volatile publishers lose what they send before discovery has
matched a reader), then ``delay`` s more. The delay counts from that match, so it is time
a subscriber gets after it joined, whenever that is (matching a new reader took 0.01–2.6 s
here): each side processes the other's discovery announcement on its own, so the writer may
see the reader before the reader has matched the writer, and a reliable writer resends
what the reader dropped meanwhile in one late burst. At the end the node plays again (``loop``),
or waits until every reliable reader has acknowledged and shuts down with exit code 0
(``exit_at_end``), or idles. With no ``bag`` it comes up and idles.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.replay import CLOCK_TOPIC, BagReplay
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
from balance_estimators.nodes.recorder_node import message_class

__all__ = ["PARAMS", "bag_topics", "main", "make_node"]

NODE_NAME = "bag_replay"
EXE = "bag_replay"
ALL_TOPICS = "*"
PARAMS = [
    ParamSpec(
        "rate", "playback rate factor (2 = twice as fast)", min=0.01, max=100.0, read_only=True
    ),
    ParamSpec("bag", "bag directory or .mcap file to play ('' = none: idle)", read_only=True),
    ParamSpec(
        "start_offset", "s of the bag skipped at its start", min=0.0, max=1e6, read_only=True
    ),
    ParamSpec(
        "clock",
        "/clock: auto (from the bag, else generated), always (generated), never",
        choices=("auto", "always", "never"),
        read_only=True,
    ),
    ParamSpec(
        "clock_rate",
        "rate of generated /clock messages, Hz of bag time",
        min=0.1,
        max=1e4,
        read_only=True,
    ),
    ParamSpec("loop", "start again at the end of the bag (read at the end of each pass)"),
    ParamSpec("topics", "replayed topics; ['*'] = every topic of the bag", read_only=True),
    ParamSpec(
        "delay",
        "s to wait before playing, counted from when the subscribers matched "
        "(wait_for_subscribers) or else from creating the publishers",
        min=0.0,
        max=3600.0,
        read_only=True,
    ),
    ParamSpec(
        "wait_for_subscribers",
        "hold playback until every replayed topic but /clock has a subscriber",
        read_only=True,
    ),
    ParamSpec(
        "exit_at_end",
        "at the end (unless looping): shut down, exit 0, once every message is acknowledged",
    ),
    ParamSpec(
        "qos_depth",
        "keep-last depth of the (reliable) publishers",
        min=1,
        max=1_000_000,
        read_only=True,
    ),
]


def bag_topics(files: list[Path]) -> dict[str, str]:
    """Topic → type of the bag's MCAP files, from their summaries (unreadable ones skipped)."""
    found: dict[str, str] = {}
    for file in files:
        try:
            with file.open("rb") as stream:
                summary = make_reader(stream).get_summary()
        except Exception:  # truncated file without summary: its topics appear when played
            continue
        if summary is None:
            continue
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if schema is not None:
                found.setdefault(channel.topic, schema.name)
    return found


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    class BagReplayNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            p = declare_parameters(self, PARAMS, load_defaults(NODE_NAME, "replay.yaml"))
            self.p = p
            self.qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=int(p["qos_depth"]),
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.VOLATILE,
            )
            self.pubs: dict[str, Any] = {}
            self.skipped: set[str] = set()
            self.stopping = threading.Event()
            self.thread: threading.Thread | None = None
            self.diag = DiagnosticsCounter(self, "replay")
            # "up" is logged from the first spin: Ctrl-C right after it then meets a
            # spinning executor (not one under construction, whose __del__ would complain)
            self._up = f"{NODE_NAME} up: no bag configured (bag:=<dir or .mcap>); idle"
            if not p["bag"]:
                log_up_when_spinning(self, self._up)
                return
            wanted = [str(t) for t in p["topics"]]
            topics = None if ALL_TOPICS in wanted else wanted
            try:
                self.replay = BagReplay(
                    p["bag"],
                    rate=p["rate"],
                    topics=topics,
                    start_offset=p["start_offset"],
                    clock=p["clock"],
                    clock_rate=p["clock_rate"],
                )
            except BagError as exc:
                raise ConfigError(f"bag {p['bag']!r} cannot be replayed: {exc}") from None
            in_bag = bag_topics(self.replay.reader.files)
            for topic, msgtype in in_bag.items():
                if topics is None or topic in topics:
                    self._try_publisher(topic, msgtype)
            missing = sorted(set(topics or ()) - in_bag.keys())
            if missing and in_bag:
                self.get_logger().warning(f"topics not in the bag (nothing to replay): {missing}")
            if p["clock"] != "never":
                self._publisher(CLOCK_TOPIC, TOPIC_TYPES[CLOCK_TOPIC])
            self.diag.values["bag"] = str(p["bag"])
            self.thread = threading.Thread(target=self.play, name="bag_replay", daemon=True)
            self._up = (
                f"{NODE_NAME} up: {p['bag']} at rate {p['rate']}, topics "
                f"{sorted(self.pubs)}, clock {p['clock']}, loop {p['loop']}"
            )
            log_up_when_spinning(self, self._up, then=self.thread.start)  # then play

        def _publisher(self, topic: str, msgtype: str) -> Any:
            pub = self.pubs.get(topic)
            if pub is None:
                pub = self.create_publisher(message_class(msgtype), topic, self.qos)
                self.pubs[topic] = pub
            return pub

        def _try_publisher(self, topic: str, msgtype: str) -> Any:
            """The topic's publisher, or None (counted) when its type is not installed."""
            if topic in self.skipped:
                self.diag.counts["unsupported_type"] += 1
                return None
            try:
                return self._publisher(topic, msgtype)
            except (ImportError, AttributeError, ValueError):
                self.skipped.add(topic)
                self.diag.count(
                    "unsupported_type", f"{topic}: type {msgtype} is not installed; skipped"
                )
                return None

        def publish(self, topic: str, msgtype: str, cdr: bytes) -> None:
            """Publish one recorded message (serialized) on its topic."""
            pub = self._try_publisher(topic, msgtype)
            if pub is not None:
                pub.publish(cdr)
                self.diag.counts[f"ok {topic}"] += 1

        def _should_stop(self) -> bool:
            return self.stopping.is_set() or not self.context.ok()

        def _wait_for_subscribers(self) -> None:
            pubs = [pub for topic, pub in self.pubs.items() if topic != CLOCK_TOPIC]
            while not self._should_stop() and any(
                pub.get_subscription_count() == 0 for pub in pubs
            ):
                time.sleep(0.01)

        def play(self) -> None:
            """Playback thread: wait, play (again when looping), then end as configured."""
            log = self.get_logger()
            try:
                if self.p["wait_for_subscribers"]:
                    self._wait_for_subscribers()
                self.stopping.wait(self.p["delay"])
                while not self._should_stop():
                    stats = self.replay.play(self.publish, should_stop=self._should_stop)
                    log.info(
                        f"played {stats.messages} messages, {stats.bag_span:.3f} s of bag in "
                        f"{stats.wall_time:.3f} s (latest publish {stats.max_lateness * 1e3:.2f} "
                        "ms behind schedule)"
                    )
                    for problem in self.replay.problems:
                        log.warning(problem)
                    if not self.get_parameter("loop").value:
                        break
                    if stats.messages == 0 and not self._should_stop():
                        log.warning(
                            "nothing to replay (start_offset past the end of the bag, or no "
                            "message on the selected topics): not looping"
                        )
                        break
                if self._should_stop():
                    return
                for pub in self.pubs.values():
                    pub.wait_for_all_acked(Duration(seconds=5))
                if self.get_parameter("exit_at_end").value:
                    log.info("end of bag: shutting down")
                    self.context.try_shutdown()
                else:
                    log.info("end of bag: idle")
            except Exception:  # publishing on a context that is shutting down
                if not self._should_stop():
                    raise

        def destroy_node(self) -> None:
            """Stop playback before the publishers go."""
            self.stopping.set()
            if self.thread is not None and self.thread.is_alive():
                self.thread.join(timeout=10.0)
            super().destroy_node()

    return BagReplayNode()


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation bag_replay``)."""
    require_ros(EXE)
    return run_node(EXE, make_node)


if __name__ == "__main__":
    sys.exit(main())

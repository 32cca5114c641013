"""Replay a bag in time order with its original timing (the library half of ``bag_replay``).

:class:`BagReplay` turns a bag into a paced stream of serialized messages: each message is
handed to a ``publish(topic, msgtype, cdr)`` callback at ``start + (stamp − first) / rate``
on a monotonic clock (``start``: when the first message has been read), so a ROS node only
creates one raw publisher per topic and forwards the bytes. ``/clock`` is replayed from the bag when it has one; otherwise (or with
``clock="always"``) ``rosgraph_msgs/Clock`` messages are generated at ``clock_rate`` Hz, as
``ros2 bag play --clock`` does.

Messages are read in file order and put in stamp order through a small reorder window
(``reorder_window`` seconds), so a long bag is never loaded whole.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from mcap.reader import make_reader

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import build_message, ns_to_time
from balance_estimators.bags.reader import BagReader
from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.typestore import balance_typestore

__all__ = ["STOP_POLL", "BagReplay", "ReplayItem", "ReplayStats"]

CLOCK_TOPIC = "/clock"
STOP_POLL = 0.1
"""Longest single sleep of :meth:`BagReplay.play` between two polls of ``should_stop``, s."""


class ReplayItem(NamedTuple):
    """One message to publish: topic, type, bag stamp (ns), CDR bytes, due time (s from start)."""

    topic: str
    msgtype: str
    stamp_ns: int
    cdr: bytes
    due: float


@dataclass(frozen=True)
class ReplayStats:
    """Outcome of :meth:`BagReplay.play`.

    Attributes:
        messages: messages published (generated /clock included).
        bag_span: stamp range replayed, s.
        wall_time: monotonic time spent, s.
        max_lateness: largest delay of a publish behind its due time, s.
    """

    messages: int
    bag_span: float
    wall_time: float
    max_lateness: float


class BagReplay:
    """A bag as a paced, time-ordered stream of raw messages.

    Args:
        path: bag directory or ``.mcap`` file.
        rate: playback speed factor (> 0; 2 = twice as fast).
        topics: only these topics (default: all).
        start_offset: skip the first seconds of the bag.
        clock: ``"auto"`` (replay the bag's /clock, else generate: also when `topics`
            leaves /clock out), ``"always"`` (generate, dropping the bag's), ``"never"``.
        clock_rate: rate of generated /clock messages, Hz (bag time).
        reorder_window: stamps may run back by up to this much in file order, s.

    Raises:
        BagError: bad arguments, or the path is not a bag.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        rate: float = 1.0,
        topics: Collection[str] | None = None,
        start_offset: float = 0.0,
        clock: str = "auto",
        clock_rate: float = 100.0,
        reorder_window: float = 0.5,
    ) -> None:
        if not rate > 0.0:
            msg = f"rate must be > 0; got {rate}"
            raise BagError(msg)
        if clock not in ("auto", "always", "never"):
            msg = f'clock must be "auto", "always" or "never"; got {clock!r}'
            raise BagError(msg)
        if not clock_rate > 0.0:
            msg = f"clock_rate must be > 0 Hz; got {clock_rate}"
            raise BagError(msg)
        self.reader = BagReader(path)
        self.rate = float(rate)
        self.topics = set(topics) if topics is not None else None
        self.start_offset = max(0.0, float(start_offset))
        self.clock = clock
        self.clock_period_ns = round(1e9 / clock_rate)
        self.window_ns = round(reorder_window * 1e9)
        self._store = balance_typestore()

    @property
    def problems(self) -> list[str]:
        """What could not be read (see :class:`BagReader`)."""
        return self.reader.problems

    def _ordered(self) -> Iterator[tuple[int, str, str, bytes]]:
        heap: list[tuple[int, int, str, str, bytes]] = []
        newest = 0
        for seq, m in enumerate(self.reader.messages(self.topics, raw=True)):
            heapq.heappush(heap, (m.stamp_ns, seq, m.topic, m.msgtype, m.msg))
            newest = max(newest, m.stamp_ns)
            while heap and heap[0][0] <= newest - self.window_ns:
                stamp, _, topic, msgtype, cdr = heapq.heappop(heap)
                yield stamp, topic, msgtype, cdr
        while heap:
            stamp, _, topic, msgtype, cdr = heapq.heappop(heap)
            yield stamp, topic, msgtype, cdr

    def _clock_cdr(self, stamp_ns: int) -> bytes:
        msg = build_message(TOPIC_TYPES[CLOCK_TOPIC], {"clock": ns_to_time(stamp_ns)}, self._store)
        return bytes(self._store.serialize_cdr(msg, TOPIC_TYPES[CLOCK_TOPIC]))

    def items(self) -> Iterator[ReplayItem]:
        """The messages to publish, in stamp order, with their due times (s from start)."""
        # a topic filter without /clock replays none of the bag's: generate it then
        has_clock = (self.topics is None or CLOCK_TOPIC in self.topics) and self._bag_has_clock()
        generate = self.clock == "always" or (self.clock == "auto" and not has_clock)
        first: int | None = None
        next_clock = 0
        for stamp, topic, msgtype, cdr in self._ordered():
            if first is None:
                first = stamp + round(self.start_offset * 1e9)
                next_clock = first
            if stamp < first:
                continue
            if topic == CLOCK_TOPIC and (generate or self.clock == "never"):
                continue
            while generate and next_clock <= stamp:
                yield ReplayItem(
                    CLOCK_TOPIC,
                    TOPIC_TYPES[CLOCK_TOPIC],
                    next_clock,
                    self._clock_cdr(next_clock),
                    (next_clock - first) * 1e-9 / self.rate,
                )
                next_clock += self.clock_period_ns
            yield ReplayItem(topic, msgtype, stamp, cdr, (stamp - first) * 1e-9 / self.rate)

    def _bag_has_clock(self) -> bool:
        """Whether the bag records /clock: from metadata.yaml, else the MCAP summary."""
        meta = self.reader.metadata
        if meta is not None:
            return any(
                isinstance(entry, dict)
                and isinstance(entry.get("topic_metadata"), dict)
                and entry["topic_metadata"].get("name") == CLOCK_TOPIC
                and int(entry.get("message_count", 0) or 0) > 0
                for entry in meta.get("topics_with_message_count", []) or []
            )
        for file in self.reader.files:
            try:
                with file.open("rb") as stream:
                    summary = make_reader(stream).get_summary()
            except Exception:  # no summary (truncated): assume no /clock, generate one
                continue
            if summary is not None and any(
                c.topic == CLOCK_TOPIC for c in summary.channels.values()
            ):
                return True
        return False

    def play(
        self,
        publish: Callable[[str, str, bytes], None],
        *,
        now: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        should_stop: Callable[[], bool] = lambda: False,
    ) -> ReplayStats:
        """Publish every item at its due time; returns when done or when ``should_stop()``.

        The schedule starts when the first item has been read, not before: opening the file
        and filling the reorder window (~10 ms on a large bag) happen first, so the first
        messages are as punctual as the rest instead of late by that set-up time.

        Args:
            publish: called with (topic, msgtype, cdr bytes) for each message.
            now, sleep: the clock to pace against (monotonic seconds) and how to wait.
            should_stop: polled before each message and every ``STOP_POLL`` s of a wait
                (e.g. ``not rclpy.ok()``).

        Returns:
            What was played; ``wall_time`` counts from the start of the schedule.
        """
        items = self.items()
        head = next(items, None)
        start = now()
        count = 0
        late = 0.0
        first_stamp = last_stamp = None
        stopped = False
        for item in itertools.chain(() if head is None else (head,), items):
            # waits in slices of at most STOP_POLL seconds: a long gap in a sparse bag (or a
            # slow rate) does not hold a stop back
            while not (stopped := should_stop()):
                wait = start + item.due - now()
                if wait <= 0.0:
                    break
                sleep(min(wait, STOP_POLL))
                if wait <= STOP_POLL:
                    break
            if stopped:
                break
            late = max(late, now() - (start + item.due))
            publish(item.topic, item.msgtype, item.cdr)
            count += 1
            first_stamp = item.stamp_ns if first_stamp is None else first_stamp
            last_stamp = item.stamp_ns
        span = (
            0.0 if first_stamp is None or last_stamp is None else (last_stamp - first_stamp) * 1e-9
        )
        return ReplayStats(count, span, now() - start, late)

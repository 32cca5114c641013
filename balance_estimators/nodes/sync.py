"""Approximate-time pairing of one trigger topic with the other topics a node needs, by stamp.

Publishers on different topics (and in different processes) arrive in any order, so a node
that answers one topic with the state of several others cannot just take "the latest" of
each: `StampSync` keeps the trigger messages pending and, for each, the message of every
other topic nearest to its stamp within ``max_skew``. A choice is final once a message stamped
at or after the trigger's stamp has arrived on that topic (before that a closer one may still
come, so the trigger waits); a required topic with nothing within ``max_skew`` gives ``None``.
Messages are kept until no pending or future trigger can match them any more.

``estimator_node``, ``gait_node`` and ``tracking_node`` use it. No rclpy here: stamps
are integer nanoseconds, messages are opaque.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Matched", "StampSync", "stamp_ns"]


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (``sec``, ``nanosec``) → integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass(frozen=True)
class Matched:
    """One trigger message with the nearest message of every other topic (None: none in skew)."""

    stamp: int
    trigger: Any
    others: dict[str, Any]


class StampSync:
    """Pairs each trigger message with the other topics' messages nearest in stamp.

    Args:
        topics: names of the other topics.
        max_skew: largest accepted |stamp(trigger) − stamp(other)| [ns].
        optional: topics that do not hold a trigger back while nothing has arrived on them
            (the match is then None), e.g. a topic some set-ups never publish.
        best_effort: optional topics that, once they have published, hold back only the
            newest pending trigger: one overtaken by a later trigger goes without them (match
            None), so a publisher that stops (reconfigured, restarted) delays the answers by
            one trigger instead of stalling them.
        depth: messages kept per topic; pending: trigger messages kept waiting.
    """

    def __init__(
        self,
        topics: Sequence[str],
        max_skew: int,
        *,
        optional: Iterable[str] = (),
        best_effort: Iterable[str] = (),
        depth: int = 5000,
        pending: int = 1000,
    ) -> None:
        if max_skew < 0:
            raise ValueError(f"max_skew must be ≥ 0 ns; got {max_skew}")
        self.max_skew = int(max_skew)
        self.best_effort = frozenset(best_effort)
        self.optional = frozenset(optional) | self.best_effort
        unknown = self.optional - set(topics)
        if unknown:
            raise ValueError(f"optional topics {sorted(unknown)} are not in {list(topics)}")
        self.buffers: dict[str, deque[tuple[int, Any]]] = {t: deque(maxlen=depth) for t in topics}
        self.pending: deque[tuple[int, Any]] = deque(maxlen=pending)
        self.last_trigger = -1

    def add(self, topic: str, stamp: int, msg: Any) -> None:
        """Buffer a message of one of the other topics (stamps may come in any order)."""
        buf = self.buffers[topic]
        if buf and stamp < buf[-1][0]:
            items = sorted([*buf, (stamp, msg)], key=lambda sm: sm[0])
            buf.clear()
            buf.extend(items)
        else:
            buf.append((stamp, msg))

    def trigger(self, stamp: int, msg: Any) -> str | None:
        """Queue a trigger message; returns why it was refused or displaced one, else None.

        ``"out_of_order"``: not newer than the previous trigger (refused);
        ``"overflow"``: the oldest pending trigger was dropped to make room.
        """
        newest = self.pending[-1][0] if self.pending else self.last_trigger
        if stamp <= newest:
            return "out_of_order"
        full = len(self.pending) == self.pending.maxlen
        self.pending.append((stamp, msg))
        return "overflow" if full else None

    def newest(self, topic: str) -> tuple[int, Any] | None:
        """(stamp, message) most recently stamped on ``topic``, or None."""
        buf = self.buffers[topic]
        return buf[-1] if buf else None

    def match(self, topic: str, stamp: int) -> tuple[Any, bool]:
        """(message nearest ``stamp`` within max_skew or None, whether to wait for more)."""
        buf = self.buffers[topic]
        best, best_dt = None, self.max_skew + 1
        for t, m in buf:
            dt = abs(t - stamp)
            if dt < best_dt:
                best, best_dt = m, dt
            elif t > stamp:
                break
        newest = buf[-1][0] if buf else -1
        wait = newest < stamp and not (topic in self.optional and not buf)
        if topic in self.best_effort and self.pending and self.pending[-1][0] > stamp:
            wait = False  # overtaken: a later trigger is here, this one goes without
        return best, wait

    def prune(self, stamp: int) -> None:
        """Forget messages too old for a trigger at ``stamp`` and any later one."""
        horizon = stamp - self.max_skew
        for buf in self.buffers.values():
            while len(buf) > 1 and buf[1][0] < horizon:
                buf.popleft()

    def ready(self) -> Iterator[Matched]:
        """Yield every pending trigger whose matches are final, oldest first."""
        while self.pending:
            stamp, msg = self.pending[0]
            self.prune(stamp)
            others: dict[str, Any] = {}
            for topic in self.buffers:
                best, wait = self.match(topic, stamp)
                if wait:
                    return
                others[topic] = best
            self.pending.popleft()
            self.last_trigger = stamp
            yield Matched(stamp, msg, others)

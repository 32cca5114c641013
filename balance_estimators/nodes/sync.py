"""Approximate-time pairing of one trigger topic with the other topics a node needs, by stamp.

Publishers on different topics (and in different processes) arrive in any order, so a node
that answers one topic with the state of several others cannot just take "the latest" of
each: `StampSync` keeps the trigger messages pending and, for each, the message of every
other topic nearest to its stamp within ``max_skew``. A choice is final once a message stamped
at or after the trigger's stamp has arrived on that topic (before that a closer one may still
come, so the trigger waits); a required topic with nothing within ``max_skew`` gives ``None``.
Messages are kept until no pending or future trigger can match them any more.

A stamp far in the future (a publisher's clock glitch) must not stall the pairing: another
topic's message an hour ahead would make every match final at once (its newest stamp is past
every trigger), a trigger an hour ahead would wait an hour and make every later, correct one
"out of order". So a message that jumps more than ``max_lead`` past its own topic's previous
stamp and past every other topic's newest is *suspect*: kept, but not taken as proof that
nothing closer will come, until another topic's stamp comes near it (the streams really
jumped, together; then it counts as any other). Pending triggers far ahead of the trigger
that follows them and of every other topic are dropped for it (``"future_displaced"``).

``estimator_node``, ``gait_node`` and ``tracking_node`` use it. No rclpy here: stamps
are integer nanoseconds, messages are opaque.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["MAX_LEAD", "Matched", "StampSync", "stamp_ns"]

MAX_LEAD = 2_000_000_000
"""Default ``StampSync.max_lead`` [ns]: 2 s ahead of its stream and of all others is a glitch."""
_TRIGGER = "\0trigger"  # the trigger topic's key among the offered stamps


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
        max_lead: a stamp more than this ahead of its topic's previous one and of every other
            topic's newest is suspect, a trigger this far ahead of the next one and of the
            other topics displaced [ns] (module docstring).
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
        max_lead: int = MAX_LEAD,
    ) -> None:
        if max_skew < 0:
            raise ValueError(f"max_skew must be ≥ 0 ns; got {max_skew}")
        if max_lead <= max_skew:
            raise ValueError(f"max_lead must be > max_skew ({max_skew} ns); got {max_lead}")
        self.max_skew = int(max_skew)
        self.max_lead = int(max_lead)
        self._offered: dict[str, int] = {}  # latest stamp per topic (and the trigger)
        self.best_effort = frozenset(best_effort)
        self.optional = frozenset(optional) | self.best_effort
        unknown = self.optional - set(topics)
        if unknown:
            raise ValueError(f"optional topics {sorted(unknown)} are not in {list(topics)}")
        self.buffers: dict[str, deque[tuple[int, Any]]] = {t: deque(maxlen=depth) for t in topics}
        self.pending: deque[tuple[int, Any]] = deque(maxlen=pending)
        self.last_trigger = -1
        self.suspect: dict[str, set[int]] = {t: set() for t in topics}
        """Per topic, the stamps of buffered messages suspected as clock glitches."""

    def _offer(self, key: str, stamp: int) -> bool:
        """Record `stamp` as the latest of `key` (a topic or the trigger); clear the other
        topics' suspects it comes near; whether it is itself suspect (module docstring)."""
        previous = self._offered.get(key)
        self._offered[key] = stamp
        for topic, suspects in self.suspect.items():
            if topic != key and suspects:
                suspects.difference_update([t for t in suspects if t <= stamp + self.max_lead])
        others = [t for k, t in self._offered.items() if k != key]
        if previous is not None and stamp <= previous + self.max_lead:
            return False
        if previous is None and not others:
            return False
        return not others or stamp > max(others) + self.max_lead

    def add(self, topic: str, stamp: int, msg: Any) -> None:
        """Buffer a message of one of the other topics (stamps may come in any order)."""
        if self._offer(topic, stamp):
            self.suspect[topic].add(stamp)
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
        ``"future_displaced"``: pending triggers far ahead of this one and of the other
        topics (clock glitches, module docstring) were dropped, this one queued;
        ``"overflow"``: the oldest pending trigger was dropped to make room.
        """
        self._offer(_TRIGGER, stamp)
        newest = self.pending[-1][0] if self.pending else self.last_trigger
        if stamp <= newest:
            others = [t for k, t in self._offered.items() if k != _TRIGGER]
            horizon = max([stamp, *others]) + self.max_lead
            if not self.pending or newest <= horizon:
                return "out_of_order"
            while self.pending and self.pending[-1][0] > horizon:
                self.pending.pop()
            if self.pending and stamp <= self.pending[-1][0]:
                return "out_of_order"
            self.pending.append((stamp, msg))
            return "future_displaced"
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
        newest = -1
        suspects = self.suspect[topic]
        for t, _ in reversed(buf):  # the newest stamp that is not a suspected glitch
            if t not in suspects:
                newest = t
                break
        wait = newest < stamp and not (topic in self.optional and not buf)
        if topic in self.best_effort and self.pending and self.pending[-1][0] > stamp:
            wait = False  # overtaken: a later trigger is here, this one goes without
        return best, wait

    def prune(self, stamp: int) -> None:
        """Forget messages too old for a trigger at ``stamp`` and any later one."""
        horizon = stamp - self.max_skew
        for topic, buf in self.buffers.items():
            while len(buf) > 1 and buf[1][0] < horizon:
                self.suspect[topic].discard(buf.popleft()[0])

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

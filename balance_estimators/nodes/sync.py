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
"out of order". So a stamp that jumps more than ``max_lead`` past its own stream's last
trusted stamp and past every other stream's is *suspect*: a suspect message is kept but not
taken as proof that nothing closer will come (nor as the topic's newest), a suspect trigger
waits without pruning anything. A jump is real when a second stream makes it too (a suspect
of another stream within ``max_lead``), or when the other streams' time reaches it; a
suspect trigger is dropped for the next trigger older than it (``"future_displaced"``).

``estimator_node``, ``gait_node`` and ``tracking_node`` use it. No rclpy here: stamps
are integer nanoseconds, messages are opaque.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["MAX_LEAD", "TRIGGER", "Matched", "StampSync", "stamp_ns"]

MAX_LEAD = 2_000_000_000
"""Least default ``StampSync.max_lead`` [ns]: 2 s ahead of its stream and all others is a glitch."""
TRIGGER = "\0trigger"
"""The trigger stream's key in ``StampSync.suspect``."""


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
        max_lead: a stamp more than this ahead of its stream's last trusted one and of every
            other stream's is suspect [ns] (module docstring; default: 2 s or 4 max_skew).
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
        max_lead: int | None = None,
    ) -> None:
        if max_skew < 0:
            raise ValueError(f"max_skew must be ≥ 0 ns; got {max_skew}")
        if max_lead is None:
            max_lead = max(MAX_LEAD, 4 * int(max_skew))
        if max_lead <= max_skew:
            raise ValueError(f"max_lead must be > max_skew ({max_skew} ns); got {max_lead}")
        self.max_skew = int(max_skew)
        self.max_lead = int(max_lead)
        self._trusted: dict[str, int] = {}  # last stamp not suspect, per topic and the trigger
        self.best_effort = frozenset(best_effort)
        self.optional = frozenset(optional) | self.best_effort
        unknown = self.optional - set(topics)
        if unknown:
            raise ValueError(f"optional topics {sorted(unknown)} are not in {list(topics)}")
        self.buffers: dict[str, deque[tuple[int, Any]]] = {t: deque(maxlen=depth) for t in topics}
        self.pending: deque[tuple[int, Any]] = deque(maxlen=pending)
        self.last_trigger = -1
        self.suspect: dict[str, set[int]] = {t: set() for t in (*topics, TRIGGER)}
        """Per topic (and ``TRIGGER``), the stamps suspected as clock glitches."""

    def _offer(self, key: str, stamp: int) -> bool:
        """Judge `stamp` on `key` (a topic or ``TRIGGER``): whether it is suspect (module
        docstring); a stamp that is not vindicates the other streams' suspects up to it."""
        lead = self.max_lead
        mine = self._trusted.get(key)
        others = [t for k, t in self._trusted.items() if k != key]
        ahead_of_others = not others or stamp > max(others) + lead
        if mine is None:
            jump = bool(others) and ahead_of_others
        else:
            jump = stamp > mine + lead and ahead_of_others
        if jump and not any(
            any(abs(t - stamp) <= lead for t in suspects)
            for k, suspects in self.suspect.items()
            if k != key
        ):
            self.suspect[key].add(stamp)
            return True
        self._trusted[key] = stamp
        for k, suspects in self.suspect.items():  # now backed (or reached) by this stream
            if k != key and suspects:
                near = [t for t in suspects if t <= stamp + lead]
                if near:
                    suspects.difference_update(near)
                    self._trusted[k] = max(self._trusted.get(k, -1), *near)
        return False

    def add(self, topic: str, stamp: int, msg: Any) -> None:
        """Buffer a message of one of the other topics (stamps may come in any order)."""
        self._offer(topic, stamp)  # a suspect stamp is marked in self.suspect[topic]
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
        topics (clock glitches, module docstring) were dropped (this one is queued if it is
        newer than the last answered trigger);
        ``"overflow"``: the oldest pending trigger was dropped to make room.
        """
        self._offer(TRIGGER, stamp)
        suspects = self.suspect[TRIGGER]
        others = [t for k, t in self._trusted.items() if k != TRIGGER]
        horizon = max([stamp, *others]) + self.max_lead  # beyond it: a glitch, marked or not
        displaced = False
        while self.pending and stamp < self.pending[-1][0]:
            last = self.pending[-1][0]
            if last not in suspects and last <= horizon:
                break
            self.pending.pop()
            suspects.discard(last)
            displaced = True
        if displaced and self._trusted.get(TRIGGER, -1) > horizon:
            self._trusted[TRIGGER] = stamp  # an unmarked glitch (the very first stamp)
        newest = self.pending[-1][0] if self.pending else self.last_trigger
        if stamp <= newest:
            return "future_displaced" if displaced else "out_of_order"
        full = len(self.pending) == self.pending.maxlen
        self.pending.append((stamp, msg))
        if displaced:
            return "future_displaced"
        return "overflow" if full else None

    def newest(self, topic: str) -> tuple[int, Any] | None:
        """(stamp, message) most recently stamped on ``topic`` and not suspect, or None."""
        suspects = self.suspect[topic]
        for item in reversed(self.buffers[topic]):
            if item[0] not in suspects:
                return item
        return None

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
        latest = self.newest(topic)  # a suspected glitch proves nothing
        newest = latest[0] if latest is not None else -1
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
            if stamp in self.suspect[TRIGGER]:
                return  # a suspected glitch: wait for the streams or the next trigger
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

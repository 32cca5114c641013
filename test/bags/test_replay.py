"""Bag replay: stamp order, pacing by rate, /clock replayed or generated, topic filter."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.recorder import BagRecorder
from balance_estimators.bags.replay import STOP_POLL, BagReplay
from balance_estimators.bags.typestore import balance_typestore

JS = "sensor_msgs/msg/JointState"
JS_TOPIC = "/joint_states"


class FakeClock:
    """A monotonic clock that only advances when slept on."""

    def __init__(self) -> None:
        self.t = 100.0

    def now(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


def _bag(path: Path, *, clock: bool) -> Path:
    """Joint states every 10 ms for 0.1 s, written slightly out of order; optional /clock."""
    with BagRecorder(path) as rec:
        for i in (0, 2, 1, 3, 5, 4, 6, 7, 8, 9, 10):
            stamp = 1_000_000_000 + i * 10_000_000
            rec.write("/joint_states", JS, stamp, {"header": {"stamp": stamp}})
            if clock:
                rec.write("/clock", "rosgraph_msgs/msg/Clock", stamp, {"clock": stamp})
    return path


def test_messages_come_in_stamp_order_paced_by_rate(tmp_path: Path) -> None:
    """At rate 2, a message 50 ms into the bag is published 25 ms after the start."""
    clock = FakeClock()
    published: list[tuple[str, float]] = []
    replay = BagReplay(
        _bag(tmp_path / "b", clock=True), rate=2.0, topics=["/joint_states"], clock="never"
    )
    stats = replay.play(
        lambda topic, _type, _cdr: published.append((topic, clock.now() - 100.0)),
        now=clock.now,
        sleep=clock.sleep,
    )
    assert [t for _, t in published] == pytest.approx([i * 0.005 for i in range(11)])
    assert stats.messages == 11 and stats.bag_span == pytest.approx(0.1)
    assert stats.max_lateness == pytest.approx(0.0, abs=1e-12)


def test_a_stop_during_a_long_wait_is_seen_within_a_poll(tmp_path: Path) -> None:
    """At rate 0.01 the second message is due 1 s after the first; a stop requested 0.25 s
    into that wait ends the playback by 0.3 s, not at the message."""
    clock = FakeClock()
    published: list[float] = []
    replay = BagReplay(_bag(tmp_path / "b", clock=False), rate=0.01, clock="never")
    stats = replay.play(
        lambda _topic, _type, _cdr: published.append(clock.now() - 100.0),
        now=clock.now,
        sleep=clock.sleep,
        should_stop=lambda: clock.now() - 100.0 >= 0.25,
    )
    assert published == [0.0] and stats.messages == 1
    assert 0.25 <= clock.now() - 100.0 <= 0.25 + STOP_POLL


def test_schedule_starts_when_the_first_message_is_read(tmp_path: Path) -> None:
    """Reading the first message costs time (opening the file, filling the reorder window:
    here 50 ms on the fake clock): the schedule starts after it, so every message, the
    first ones included, goes out exactly at its due time after the first (no lateness),
    and wall_time is the bag span / rate, not that plus the opening time."""
    clock = FakeClock()

    class SlowToOpen(BagReplay):
        def _ordered(self) -> Iterator[tuple[int, str, str, bytes]]:
            clock.sleep(0.05)
            yield from super()._ordered()

    replay = SlowToOpen(_bag(tmp_path / "slow", clock=False), topics=[JS_TOPIC], clock="never")
    published: list[float] = []
    stats = replay.play(
        lambda _topic, _type, _cdr: published.append(clock.now()),
        now=clock.now,
        sleep=clock.sleep,
    )
    assert [t - published[0] for t in published] == pytest.approx([i * 0.01 for i in range(11)])
    assert stats.max_lateness == pytest.approx(0.0, abs=1e-12)
    assert stats.wall_time == pytest.approx(0.1)


def test_empty_selection_plays_nothing(tmp_path: Path) -> None:
    """A topic filter that matches nothing: no publish, zero stats, no error."""
    replay = BagReplay(_bag(tmp_path / "none", clock=False), topics=["/absent"], clock="never")
    published: list[str] = []
    stats = replay.play(lambda topic, _type, _cdr: published.append(topic), sleep=lambda _: None)
    assert published == [] and stats.messages == 0 and stats.bag_span == 0.0


def test_clock_is_generated_when_the_bag_has_none(tmp_path: Path) -> None:
    """Without /clock in the bag, /clock is generated at clock_rate over the bag time."""
    store = balance_typestore()
    replay = BagReplay(_bag(tmp_path / "noclock", clock=False), clock_rate=50.0)
    clocks = [i for i in replay.items() if i.topic == "/clock"]
    assert [c.stamp_ns for c in clocks] == [1_000_000_000 + k * 20_000_000 for k in range(6)]
    msg = store.deserialize_cdr(clocks[1].cdr, "rosgraph_msgs/msg/Clock")
    assert (msg.clock.sec, msg.clock.nanosec) == (1, 20_000_000)


def test_recorded_clock_is_replayed_not_duplicated(tmp_path: Path) -> None:
    """With /clock in the bag ("auto"), exactly the recorded /clock messages are replayed."""
    items = list(BagReplay(_bag(tmp_path / "clock", clock=True)).items())
    assert sum(i.topic == "/clock" for i in items) == 11
    stamps = [i.stamp_ns for i in items]
    assert stamps == sorted(stamps)


def test_clock_is_generated_when_the_topic_filter_leaves_the_bags_out(tmp_path: Path) -> None:
    """A bag with /clock replayed with topics=["/joint_states"] ("auto"): the bag's /clock
    is not read, so /clock is generated (nodes on sim time would otherwise stall)."""
    replay = BagReplay(
        _bag(tmp_path / "clock", clock=True), topics=["/joint_states"], clock_rate=50.0
    )
    items = list(replay.items())
    clocks = [i.stamp_ns for i in items if i.topic == "/clock"]
    assert clocks == [1_000_000_000 + k * 20_000_000 for k in range(6)]
    assert sum(i.topic == "/joint_states" for i in items) == 11


def test_start_offset_skips_the_beginning(tmp_path: Path) -> None:
    """start_offset = 0.05 s drops the first five joint states; due times restart at 0."""
    items = [
        i
        for i in BagReplay(_bag(tmp_path / "off", clock=False), start_offset=0.05).items()
        if i.topic == "/joint_states"
    ]
    assert len(items) == 6 and items[0].due == 0.0


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    """Non-positive rate or an unknown clock mode: BagError saying what is expected."""
    bag = _bag(tmp_path / "args", clock=False)
    with pytest.raises(BagError, match="rate must be > 0"):
        BagReplay(bag, rate=0.0)
    with pytest.raises(BagError, match="clock must be"):
        BagReplay(bag, clock="sometimes")

"""StampSync: each trigger gets the nearest message of every other topic, once that is final."""

from __future__ import annotations

import pytest

from balance_estimators.nodes.sync import StampSync

MS = 1_000_000


def _ready(sync: StampSync) -> list[tuple[int, dict[str, object]]]:
    return [(m.stamp, m.others) for m in sync.ready()]


def test_trigger_waits_until_a_later_or_equal_stamp_arrives() -> None:
    """A trigger is held while a closer message may still come, then paired with the nearest."""
    sync = StampSync(("a", "b"), max_skew=5 * MS)
    sync.add("a", 9 * MS, "a9")
    sync.trigger(10 * MS, "t10")
    assert _ready(sync) == []  # "b" has nothing yet, "a" only an earlier one
    sync.add("b", 10 * MS, "b10")
    assert _ready(sync) == []  # "a" could still deliver 10 ms
    sync.add("a", 11 * MS, "a11")
    assert _ready(sync) == [(10 * MS, {"a": "a9", "b": "b10"})]  # 9 and 11 tie: first wins


def test_messages_outside_the_skew_give_none() -> None:
    """Nothing within max_skew of the trigger → None for that topic (the caller counts it)."""
    sync = StampSync(("a",), max_skew=2 * MS)
    sync.add("a", 1 * MS, "a1")
    sync.add("a", 20 * MS, "a20")
    sync.trigger(10 * MS, "t")
    assert _ready(sync) == [(10 * MS, {"a": None})]


def test_late_out_of_order_messages_are_sorted_in() -> None:
    """Messages of one topic arriving out of stamp order still match by stamp."""
    sync = StampSync(("a",), max_skew=1 * MS)
    sync.add("a", 30 * MS, "a30")
    sync.add("a", 10 * MS, "a10")
    sync.trigger(10 * MS, "t10")
    sync.trigger(30 * MS, "t30")
    assert _ready(sync) == [(10 * MS, {"a": "a10"}), (30 * MS, {"a": "a30"})]


def test_triggers_must_be_newer_and_pending_is_bounded() -> None:
    """An old or repeated trigger stamp is refused; a full queue drops its oldest trigger."""
    sync = StampSync(("a",), max_skew=0, pending=2)
    assert sync.trigger(10, "t10") is None
    assert sync.trigger(10, "again") == "out_of_order"
    assert sync.trigger(5, "old") == "out_of_order"
    assert sync.trigger(20, "t20") is None
    assert sync.trigger(30, "t30") == "overflow"
    assert [m for m, _ in sync.pending] == [20, 30]
    sync.add("a", 30, "a30")
    assert [s for s, _ in _ready(sync)] == [20, 30]
    assert sync.trigger(25, "late") == "out_of_order"  # older than the last one answered


def test_optional_topic_does_not_hold_triggers_until_it_publishes() -> None:
    """An optional topic that never published gives None at once; once it has, it is waited for."""
    sync = StampSync(("a", "opt"), max_skew=0, optional=("opt",))
    sync.add("a", 10, "a10")
    sync.trigger(10, "t10")
    assert _ready(sync) == [(10, {"a": "a10", "opt": None})]
    sync.add("opt", 15, "o15")
    sync.add("a", 20, "a20")
    sync.trigger(20, "t20")
    assert _ready(sync) == []
    sync.add("opt", 20, "o20")
    assert _ready(sync) == [(20, {"a": "a20", "opt": "o20"})]
    with pytest.raises(ValueError, match="not in"):
        StampSync(("a",), 0, optional=("b",))


def test_a_best_effort_topic_holds_back_only_the_newest_trigger() -> None:
    """A best-effort topic is optional and, once it has published, waited for only by the
    newest pending trigger: a publisher that stops delays answers by one trigger, never
    stalls them."""
    sync = StampSync(("a", "be"), max_skew=0, best_effort=("be",))
    sync.add("a", 10, "a10")
    sync.trigger(10, "t10")
    assert _ready(sync) == [(10, {"a": "a10", "be": None})]  # never published: optional
    sync.add("be", 20, "b20")
    sync.add("a", 20, "a20")
    sync.trigger(20, "t20")
    assert _ready(sync) == [(20, {"a": "a20", "be": "b20"})]
    for t in (30, 40):  # "be" stops publishing
        sync.add("a", t, f"a{t}")
    sync.trigger(30, "t30")
    assert _ready(sync) == []  # the newest trigger waits for it
    sync.trigger(40, "t40")
    assert _ready(sync) == [(30, {"a": "a30", "be": None})]  # overtaken: goes without
    sync.add("be", 40, "b40")
    assert _ready(sync) == [(40, {"a": "a40", "be": "b40"})]


def test_buffers_forget_what_no_trigger_can_match() -> None:
    """After a trigger is answered, messages older than its stamp − max_skew are pruned."""
    sync = StampSync(("a",), max_skew=5)
    for t in range(0, 100, 10):
        sync.add("a", t, t)
    sync.trigger(90, "t")
    assert _ready(sync) == [(90, {"a": 90})]
    assert [t for t, _ in sync.buffers["a"]] == [80, 90]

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


S = 1_000_000_000
HOUR = 3600 * S


def _stream(sync: StampSync, t0: int, n: int, *, topics: tuple[str, ...] = ("a", "b")) -> list:
    """n ticks 5 ms apart from t0: every other topic, then the trigger; what trigger() said."""
    said = []
    for i in range(n):
        t = t0 + i * 5 * MS
        for topic in topics:
            sync.add(topic, t, f"{topic}{i}")
        said.append(sync.trigger(t, f"t{i}"))
    return said


def test_a_trigger_stamped_an_hour_ahead_is_dropped_for_the_next_one() -> None:
    """Without it the glitched trigger waited an hour and every later one was out of order."""
    sync = StampSync(("a", "b"), max_skew=5 * MS)
    assert _stream(sync, S, 10) == [None] * 10
    assert [m for m, _ in _ready(sync)][-1] == S + 45 * MS
    assert sync.trigger(S + HOUR, "glitch") is None  # queued; nothing to judge it by yet
    said = _stream(sync, S + 50 * MS, 100)
    assert said == ["future_displaced"] + [None] * 99
    assert [m for m, _ in _ready(sync)] == [S + 50 * MS + i * 5 * MS for i in range(100)]


def test_an_other_topics_message_an_hour_ahead_does_not_make_matches_final() -> None:
    """Without the check, a's message an hour ahead made every later trigger final at once,
    before its own "a" message came: matched to the previous tick's (stale) or None."""
    sync = StampSync(("a", "b"), max_skew=2 * MS)
    _stream(sync, S, 5)
    _ready(sync)
    sync.add("a", S + HOUR, "glitch")
    assert sync.suspect["a"] == {S + HOUR}
    t = S + 25 * MS
    sync.add("b", t, "b5")
    sync.trigger(t, "t5")
    assert _ready(sync) == []  # waits for a's message at t, as it should
    sync.add("a", t, "a5")
    assert _ready(sync) == [(t, {"a": "a5", "b": "b5"})]


def test_streams_that_really_jump_pair_on_at_once() -> None:
    """Every topic jumps 10 s ahead together (a clock set forward, a test's new time base),
    one message at a time: a's first message at the new time is suspect until b's comes
    near it, and every tick at the new time is paired with its own messages."""
    sync = StampSync(("a", "b"), max_skew=5 * MS)
    _stream(sync, S, 5)
    _ready(sync)
    sync.add("a", 11 * S, "a0")
    assert sync.suspect["a"] == {11 * S}
    sync.add("b", 11 * S, "b0")
    assert sync.suspect["a"] == set()
    assert sync.trigger(11 * S, "t0") is None
    assert _ready(sync) == [(11 * S, {"a": "a0", "b": "b0"})]


def test_triggers_queued_alone_far_ahead_are_dropped_for_the_first_real_one() -> None:
    """Start-up: a glitched trigger before any other topic published is queued; the next
    trigger, an hour older, replaces it ("future_displaced") instead of being out of order."""
    sync = StampSync(("a",), max_skew=5 * MS)
    assert sync.trigger(S + HOUR, "glitch") is None
    assert sync.trigger(S, "t0") == "future_displaced"
    assert [m for _, m in sync.pending] == ["t0"]
    sync.add("a", S, "a0")
    assert _ready(sync) == [(S, {"a": "a0"})]


def test_max_lead_must_exceed_the_skew() -> None:
    with pytest.raises(ValueError, match="max_lead must be > max_skew"):
        StampSync(("a",), max_skew=5 * MS, max_lead=5 * MS)


def test_a_displaced_glitch_lets_no_trigger_older_than_an_answered_one_through() -> None:
    sync = StampSync(("a",), max_skew=5 * MS)
    sync.add("a", S + 100 * MS, "a100")
    sync.trigger(S + 100 * MS, "t100")
    assert [m for m, _ in _ready(sync)] == [S + 100 * MS]
    sync.trigger(S + HOUR, "glitch")
    assert sync.trigger(S + 50 * MS, "t50") == "future_displaced"  # the glitch goes, t50 too
    assert list(sync.pending) == [] and sync.last_trigger == S + 100 * MS


def test_a_glitch_dropped_for_an_out_of_order_trigger_is_still_reported() -> None:
    sync = StampSync(("a",), max_skew=5 * MS)
    sync.add("a", S, "a0")
    sync.trigger(S, "t0")
    _ready(sync)
    sync.trigger(S + 10 * MS, "t10")
    sync.trigger(S + HOUR, "glitch")
    assert sync.trigger(S + 5 * MS, "t5") == "future_displaced"
    assert [m for _, m in sync.pending] == ["t10"]


def test_two_glitches_in_a_row_on_one_topic_are_both_suspect() -> None:
    """The second glitch is near the first, not near any trusted stamp: still suspect."""
    sync = StampSync(("a", "b"), max_skew=2 * MS)
    _stream(sync, S, 5)
    _ready(sync)
    sync.add("a", S + HOUR, "g1")
    sync.add("a", S + HOUR + 5 * MS, "g2")
    assert sync.suspect["a"] == {S + HOUR, S + HOUR + 5 * MS}
    t = S + 25 * MS
    sync.add("b", t, "b5")
    sync.trigger(t, "t5")
    assert _ready(sync) == []  # waits for a's own message at t
    assert sync.newest("a") == (S + 20 * MS, "a4")  # what the gait watchdog reads


def test_a_glitched_trigger_at_the_head_prunes_nothing() -> None:
    """While a glitched trigger waits at the head, the messages the next (real) trigger
    needs stay buffered; it then gets its own match."""
    sync = StampSync(("a",), max_skew=3 * MS)
    sync.add("a", S, "a0")
    sync.trigger(S, "t0")
    _ready(sync)
    sync.trigger(S + HOUR, "glitch")
    for k in range(5, 11):
        sync.add("a", S + k * MS, f"a{k}")
        assert _ready(sync) == []
    assert sync.trigger(S + 5 * MS, "t5") == "future_displaced"
    assert _ready(sync) == [(S + 5 * MS, {"a": "a5"})]


def test_a_large_skew_raises_the_lead_instead_of_failing() -> None:
    """input.max_skew may be up to 10 s: the default lead is then 4 max_skew."""
    sync = StampSync(("a",), max_skew=10 * S)
    assert sync.max_lead == 40 * S

"""Columnar CDR decoding equals per-message deserialization, including layout changes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.bags.columnar import cdr_layout, decode_columns
from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import build_message
from balance_estimators.bags.typestore import balance_typestore

JS = "sensor_msgs/msg/JointState"
NAMES = [f"joint_{k}" for k in range(5)]


def _js(names: list[str], pos: np.ndarray, vel: np.ndarray, stamp: int) -> bytes:
    store = balance_typestore()
    msg = build_message(
        JS,
        {
            "header": {"stamp": stamp, "frame_id": "w"},
            "name": names,
            "position": pos,
            "velocity": vel,
        },
    )
    return bytes(store.serialize_cdr(msg, JS))


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.lists(st.floats(-1e6, 1e6), min_size=5, max_size=5),
            st.integers(0, 2**40),
        ),
        min_size=1,
        max_size=20,
    )
)
def test_columns_equal_deserialized_fields(rows: list[tuple[list[float], int]]) -> None:
    """For any positions and stamps, the stacked columns equal rosbags' decoding."""
    store = balance_typestore()
    payloads = [_js(NAMES, np.array(p), -np.array(p), s) for p, s in rows]
    cols = decode_columns(
        store, JS, payloads, ["header.stamp.sec", "header.stamp.nanosec", "position", "velocity"]
    )
    for i, payload in enumerate(payloads):
        msg = store.deserialize_cdr(payload, JS)
        assert cols["header.stamp.sec"][i] == msg.header.stamp.sec
        assert cols["header.stamp.nanosec"][i] == msg.header.stamp.nanosec
        np.testing.assert_array_equal(cols["position"][i], msg.position)
        np.testing.assert_array_equal(cols["velocity"][i], msg.velocity)


def test_layout_offsets_follow_cdr_alignment() -> None:
    """float64 arrays start 8-aligned relative to the encapsulation header's end."""
    layout = cdr_layout(balance_typestore(), JS, _js(NAMES, np.zeros(5), np.zeros(5), 0))
    assert layout["header.stamp.sec"].offset == 4
    assert (layout["position"].offset - 4) % 8 == 0 and layout["position"].count == 5


def test_differing_layout_uses_the_fallback() -> None:
    """A message with another joint order is decoded through the fallback mapping."""
    store = balance_typestore()
    pos = np.arange(5.0)
    payloads = [
        _js(NAMES, pos, pos, 1),
        _js(NAMES[::-1], pos[::-1], pos[::-1], 2),  # same joints, reversed order
    ]

    def by_name(msg: object) -> dict[str, object]:
        order = {n: i for i, n in enumerate(msg.name)}  # type: ignore[attr-defined]
        return {"position": np.asarray(msg.position)[[order[n] for n in NAMES]]}  # type: ignore[attr-defined]

    cols = decode_columns(store, JS, payloads, ["position"], by_name)
    np.testing.assert_array_equal(cols["position"], [pos, pos])
    with pytest.raises(BagError, match="differ in layout"):
        decode_columns(store, JS, payloads, ["position"])


def test_unknown_path_is_named() -> None:
    """Asking for a field that is not numeric in the layout raises BagError naming it."""
    with pytest.raises(BagError, match="name"):
        decode_columns(balance_typestore(), JS, [_js(NAMES, np.zeros(5), np.zeros(5), 0)], ["name"])


def test_trailing_padding_after_the_message_is_ignored() -> None:
    """Payloads with (varying) bytes after the message still take the columnar path."""
    store = balance_typestore()
    base = [_js(NAMES, np.full(5, float(i)), np.zeros(5), i) for i in range(4)]
    padded = [p + bytes([i]) * 8 for i, p in enumerate(base)]
    cols = decode_columns(store, JS, padded, ["position"])
    np.testing.assert_array_equal(cols["position"][:, 0], [0.0, 1.0, 2.0, 3.0])

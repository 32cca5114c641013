"""nodes/cdr.py against rclpy's own serialization: random messages round-trip, bad bytes raise
CdrError (never another exception), and the encoders' bytes deserialize to the messages the
dict converters build."""

from __future__ import annotations

import random

import numpy as np
import pytest

pytest.importorskip("rclpy")
from balance_msgs.msg import BalanceEstimate, FootContacts
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from ros_util import fill
from sensor_msgs.msg import JointState

from balance_estimators.bags.convert import balance_estimate_msg
from balance_estimators.nodes.cdr import (
    BalanceEstimateEncoder,
    CdrError,
    JointStateDecoder,
    decode_foot_contacts,
    decode_odometry,
    encode_point_stamped,
)
from balance_estimators.nodes.rosmsg import to_ros
from balance_estimators.status import Status
from balance_estimators.suite import ESTIMATORS, BalanceEstimateResult, BalancePoint
from balance_estimators.support_polygon import Stance


def _ns(stamp) -> int:  # type: ignore[no-untyped-def]
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _check_joint_state(got, msg) -> None:  # type: ignore[no-untyped-def]
    assert got.stamp == _ns(msg.header.stamp)
    assert got.names == tuple(msg.name)
    assert got.position.tolist() == list(msg.position)
    if len(msg.velocity):
        assert got.velocity is not None and got.velocity.tolist() == list(msg.velocity)
    else:
        assert got.velocity is None


def _check_odometry(got, msg) -> None:  # type: ignore[no-untyped-def]
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    assert got.stamp == _ns(msg.header.stamp)
    assert got.pose.tolist() == [p.x, p.y, p.z, o.x, o.y, o.z, o.w]
    assert got.twist.tolist() == [
        t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z,
    ]  # fmt: skip


def _check_contacts(got, msg) -> None:  # type: ignore[no-untyped-def]
    assert got.stamp == _ns(msg.header.stamp)
    assert len(got.feet) == len(msg.feet)
    for g, f in zip(got.feet, msg.feet, strict=True):
        w = f.wrench
        assert (g.name, g.in_contact) == (f.name, f.in_contact)
        assert g.wrench == (w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z)
        assert g.cop == (f.cop.x, f.cop.y, f.cop.z)


CASES = [
    (JointState, lambda: JointStateDecoder().decode, _check_joint_state),
    (Odometry, lambda: decode_odometry, _check_odometry),
    (FootContacts, lambda: decode_foot_contacts, _check_contacts),
]


@pytest.mark.parametrize(
    ("cls", "decoder", "check"), CASES, ids=lambda c: getattr(c, "__name__", "")
)
def test_random_messages_round_trip(cls, decoder, check) -> None:  # type: ignore[no-untyped-def]
    """Random messages (random strings, sequence lengths, values) decode to their own fields."""
    rng = random.Random(3)
    decode = decoder()  # one decoder for all: the joint-name cache must not leak across layouts
    for k in range(300):
        msg = fill(cls(), rng)
        if cls is JointState and k % 3 == 0:
            msg.velocity = []
        if cls is JointState and k % 5 == 1:  # same names again, new values: the cached layout
            msg2 = fill(cls(), rng)
            msg2.name, msg2.header.frame_id = msg.name, msg.header.frame_id
            check(decode(serialize_message(msg)), msg)
            msg = msg2
        check(decode(serialize_message(msg)), msg)


@pytest.mark.parametrize(
    ("cls", "decoder", "check"), CASES, ids=lambda c: getattr(c, "__name__", "")
)
def test_truncated_and_corrupted_bytes_raise_cdr_error(cls, decoder, check) -> None:  # type: ignore[no-untyped-def]
    """Every truncation decodes exactly when rclpy's deserializer accepts it (else CdrError);
    random byte corruption gives CdrError or the fields rclpy reads, nothing else."""
    rng = random.Random(5)
    decode = decoder()
    for _ in range(15):
        msg = fill(cls(), rng)
        full = serialize_message(msg)
        for n in range(len(full)):
            try:
                ref = deserialize_message(full[:n], cls)
            except Exception:
                with pytest.raises(CdrError):
                    decode(full[:n])
            else:
                check(decode(full[:n]), ref)
        for _ in range(200):
            buf = bytearray(full)
            for _ in range(rng.randint(1, 3)):
                buf[rng.randrange(4, len(buf))] = rng.randrange(256)
            try:
                got = decode(bytes(buf))
            except CdrError:
                continue
            check(got, deserialize_message(bytes(buf), cls))


def test_other_encapsulation_is_flagged_unsupported() -> None:
    """Big-endian CDR (0x0000) is refused as unsupported (the node then asks rclpy), not misread."""
    msg = fill(Odometry(), random.Random(1))
    buf = b"\x00\x00" + serialize_message(msg)[2:]
    with pytest.raises(CdrError) as info:
        decode_odometry(buf)
    assert info.value.unsupported
    with pytest.raises(CdrError) as info:
        decode_odometry(b"\x00\x01\x00")
    assert not info.value.unsupported


def _random_result(rng: np.random.Generator, vertices: int) -> BalanceEstimateResult:
    def v() -> np.ndarray:
        return rng.normal(size=3) * 10.0

    points = [
        BalancePoint(
            n, v(), bool(rng.random() < 0.5), bool(rng.random() < 0.5), Status(rng.integers(0, 9))
        )
        for n in ESTIMATORS
    ]
    poly = np.round(rng.normal(size=(vertices, 3)), 3)
    return BalanceEstimateResult(
        v(), v(), v(), v(), v(), v(), bool(rng.random() < 0.5), poly,
        Stance(int(rng.integers(0, 4))), v(), *points, *rng.normal(size=4).tolist(),
    )  # fmt: skip


def test_balance_estimate_bytes_deserialize_to_the_converted_message() -> None:
    """Encoded results equal (after rclpy's own round trip) the message to_ros builds from
    balance_estimate_msg, for support polygons of 0..8 vertices."""
    rng = np.random.default_rng(7)
    enc = BalanceEstimateEncoder()
    for k in range(200):
        result = _random_result(rng, k % 9)
        stamp = int(rng.integers(0, 2**60))  # sec fits int32
        ref = to_ros(BalanceEstimate, balance_estimate_msg(result, stamp))
        ref = deserialize_message(serialize_message(ref), BalanceEstimate)  # Point32 → float32
        assert deserialize_message(enc.encode(result, stamp), BalanceEstimate) == ref


def test_point_stamped_bytes_deserialize_to_the_point() -> None:
    """PointStamped bytes carry the stamp, frame "world" and the point exactly."""
    rng = np.random.default_rng(8)
    for _ in range(100):
        p = rng.normal(size=3) * 1e3
        stamp = int(rng.integers(0, 2**60))  # sec fits int32
        m = deserialize_message(encode_point_stamped(stamp, p), PointStamped)
        assert _ns(m.header.stamp) == stamp and m.header.frame_id == "world"
        assert [m.point.x, m.point.y, m.point.z] == p.tolist()

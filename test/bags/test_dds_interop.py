"""Recording real DDS traffic: raw subscription bytes → write_raw → bag → both readers.

This is the recorder node's data path without the node: every project message type is
published with rclpy (Fast DDS), received as serialized CDR (``raw=True``), forwarded
unchanged into :class:`BagRecorder`, and read back with rosbags and mcap_ros2; each decoded
message must equal what rclpy itself decodes from the same wire bytes.
"""

from __future__ import annotations

import array
import importlib
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from ros_util import fill, wait_for  # noqa: E402

from balance_estimators.bags.messages import deserialize  # noqa: E402
from balance_estimators.bags.reader import BagReader  # noqa: E402
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder  # noqa: E402
from balance_estimators.bags.typestore import balance_typestore  # noqa: E402

pytestmark = pytest.mark.dds
TYPES = sorted(set(TOPIC_TYPES.values()))


def _cls(msgtype: str) -> Any:
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _rclpy_plain(value: Any) -> Any:
    """Plain data of an rclpy message (same shape as the bag readers' plain views)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {k: _rclpy_plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple, array.array)):
        return [_rclpy_plain(v) for v in value]
    return value


@pytest.fixture(scope="module")
def node():  # type: ignore[no-untyped-def]
    rclpy.init()
    n = rclpy.create_node("test_bags_dds_interop")
    yield n
    n.destroy_node()
    rclpy.shutdown()


def test_dds_wire_bytes_recorded_raw_decode_in_both_readers(
    node: Any, tmp_path: Path, to_plain: Callable[[Any], Any]
) -> None:
    """For every project type: wire bytes → bag → rosbags and mcap_ros2 decode exactly what
    rclpy decodes from those bytes, and the bag stores the bytes unchanged."""
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    rng = random.Random(7)
    received: dict[str, list[bytes]] = {t: [] for t in TYPES}
    pubs = {}
    subs = []
    for t in TYPES:
        topic = "/bagtest/" + t.replace("/", "_")
        subs.append(
            node.create_subscription(
                _cls(t), topic, lambda m, t=t: received[t].append(bytes(m)), qos, raw=True
            )
        )
        pubs[t] = node.create_publisher(_cls(t), topic, qos)

    def spin() -> None:
        rclpy.spin_once(node, timeout_sec=0.05)

    assert wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), spin)
    for t in TYPES:
        for _ in range(3):
            pubs[t].publish(fill(_cls(t)(), rng))
    assert wait_for(lambda: all(len(v) >= 3 for v in received.values()), spin)
    path = tmp_path / "dds"
    with BagRecorder(path) as rec:
        for k, t in enumerate(TYPES):
            for i, raw in enumerate(received[t]):
                rec.write_raw("/bagtest/" + t.replace("/", "_"), t, 1000 * k + i, raw)
    store = balance_typestore()
    from_bag = {(m.msgtype, m.stamp_ns): m.msg for m in BagReader(path).messages(raw=True)}
    with (path / "dds_0.mcap").open("rb") as stream:
        decoded = {
            (schema.name, msg.log_time): dec
            for schema, _, msg, dec in make_reader(
                stream, decoder_factories=[DecoderFactory()]
            ).iter_decoded_messages()
        }
    for k, t in enumerate(TYPES):
        for i, raw in enumerate(received[t]):
            key = (t, 1000 * k + i)
            assert from_bag[key] == raw
            want = _rclpy_plain(deserialize_message(raw, _cls(t)))
            assert to_plain(deserialize(store, raw, t)) == want, t
            assert to_plain(decoded[key]) == want, t


def test_rclpy_serialize_message_padding_is_tolerated() -> None:
    """rclpy's serialize_message may append bytes after the message (8 for a JointState
    with empty arrays); rosbags refuses them, the bag reader's decoder accepts them."""
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.name = ["a"]
    msg.position = [1.0]
    raw = serialize_message(msg)
    store = balance_typestore()
    with pytest.raises(Exception, match="size mismatch"):
        store.deserialize_cdr(raw, "sensor_msgs/msg/JointState")
    decoded = deserialize(store, raw, "sensor_msgs/msg/JointState")
    assert decoded.name == ["a"] and decoded.position.tolist() == [1.0]


@pytest.mark.parametrize("msgtype", TYPES)
def test_type_hashes_equal_rosidl_generated_ones(msgtype: str) -> None:
    """The RIHS01 hashes the writer stores equal those rosidl generated for the built
    interfaces (share/<pkg>/msg/<Type>.json of the installed packages)."""
    import json
    import os

    from balance_estimators.bags.typestore import type_hash

    package, _, name = msgtype.split("/")
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    files = [Path(p) / "share" / package / "msg" / f"{name}.json" for p in prefixes]
    found = [f for f in files if f.is_file()]
    if not found:
        pytest.skip(f"{msgtype} type description not installed")
    hashes = json.loads(found[0].read_text())["type_hashes"]
    (expected,) = [h["hash_string"] for h in hashes if h["type_name"] == msgtype]
    assert type_hash(msgtype) == expected


@pytest.mark.parametrize("msgtype", TYPES)
def test_rclpy_message_objects_are_accepted_by_write(msgtype: str, tmp_path: Path) -> None:
    """BagRecorder.write takes an rclpy message object as is; the stored CDR decodes (with
    rclpy) to that same message."""
    msg = fill(_cls(msgtype)(), random.Random(11))
    with BagRecorder(tmp_path / "obj") as rec:
        rec.write("/obj", msgtype, 1, msg)
    (stored,) = [m.msg for m in BagReader(tmp_path / "obj").messages(raw=True)]
    assert _rclpy_plain(deserialize_message(stored, _cls(msgtype))) == _rclpy_plain(
        deserialize_message(serialize_message(msg), _cls(msgtype))
    )

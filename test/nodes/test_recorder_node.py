"""bag_recorder over real DDS: a live stream from another process lands in the bag, complete.

One recording per module: two recorder processes (``stamp:=receive`` and ``stamp:=header``)
record what a publisher process (this file run as a script) sends: /joint_states and
/base_odom at 200 Hz for 1 s plus 5 random balance_msgs estimates (reliable) and 5 random
foot contacts (best effort). The bags are
read back with rosbags, with mcap + mcap_ros2 and through rclpy's own decoder.
"""

from __future__ import annotations

import array
import math
import os
import random
import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import BalanceEstimate, FootContacts  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ros_util import fill, peer_process, wait_for  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NODE = ROOT / "balance_estimators" / "nodes" / "recorder_node.py"
RATE_HZ = 200
N_STATES = 200  # 1 s at 200 Hz
N_ESTIMATES = 5
T0_NS = 1_000_000_000
PERIOD_NS = 1_000_000_000 // RATE_HZ
TOPICS = {
    "/joint_states": JointState,
    "/base_odom": Odometry,
    "/balance/estimate": BalanceEstimate,
    "/foot_contacts": FootContacts,
}
COUNTS = {
    "/joint_states": N_STATES,
    "/base_odom": N_STATES,
    "/balance/estimate": N_ESTIMATES,
    "/foot_contacts": N_ESTIMATES,
}
BEST_EFFORT = "/foot_contacts"  # published best effort (few, spaced messages: none lost)


def expected(topic: str, i: int) -> Any:
    """The ``i``-th message the publisher sends on ``topic`` (deterministic)."""
    stamp = T0_NS + i * PERIOD_NS
    if topic == "/joint_states":
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        m.name = ["hip", "knee", "ankle"]
        m.position = [0.001 * i, math.sin(i), -float(i)]
        m.velocity = [1.0, 2.0 + i, math.pi]
        return m
    if topic == "/base_odom":
        m = Odometry()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        m.header.frame_id, m.child_frame_id = "world", "pelvis"
        m.pose.pose.position.x = 0.01 * i
        m.pose.pose.orientation.w = 1.0
        m.twist.twist.linear.y = -0.5 * i
        return m
    return fill(TOPICS[topic](), random.Random(i))


def publish_main(subscribers: int) -> None:
    """Publisher process: wait for ``subscribers`` recorders, send the stream, report."""
    rclpy.init()
    node = rclpy.create_node("recorder_test_publisher")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    pubs = {
        t: node.create_publisher(cls, t, best_effort if t == BEST_EFFORT else qos)
        for t, cls in TOPICS.items()
    }
    while any(p.get_subscription_count() < subscribers for p in pubs.values()):
        time.sleep(0.01)
    time.sleep(0.2)  # every recorder's reader matched on its side too
    start = time.monotonic()
    for i in range(N_STATES):
        time.sleep(max(0.0, start + i / RATE_HZ - time.monotonic()))
        pubs["/base_odom"].publish(expected("/base_odom", i))
        pubs["/joint_states"].publish(expected("/joint_states", i))
        if i % (N_STATES // N_ESTIMATES) == 0:
            pubs["/balance/estimate"].publish(expected("/balance/estimate", i // 40))
        if i % (N_STATES // N_ESTIMATES) == 20:
            pubs[BEST_EFFORT].publish(expected(BEST_EFFORT, i // 40))
    for t, p in pubs.items():
        if t != BEST_EFFORT:
            p.wait_for_all_acked()
    print(f"published {COUNTS} in {time.monotonic() - start:.3f} s", flush=True)
    try:
        while True:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass


def _plain(value: Any) -> Any:
    """Plain data of a message from rclpy, rosbags or mcap_ros2 (lists, dicts, numbers)."""
    if isinstance(value, np.ndarray | array.array):
        return list(value.tolist())
    if isinstance(value, bytes | bytearray):
        return list(value)
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "get_fields_and_field_types"):  # rclpy
        return {k: _plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if hasattr(value, "__msgtype__"):  # rosbags (a dataclass)
        return {
            k: _plain(v) for k, v in vars(value).items() if not k.isupper() and k != "__msgtype__"
        }
    slots = getattr(type(value), "__slots__", None)
    if slots:  # mcap_ros2: constants (upper case) are among the slots
        return {k: _plain(getattr(value, k)) for k in slots if not k.isupper()}
    return value


def _latest_counts(diags: list[Any]) -> dict[str, dict[str, int]]:
    """The latest numeric diagnostics values of each node (by hardware id)."""
    return {
        st.hardware_id: {kv.key: int(kv.value) for kv in st.values if kv.value.isdigit()}
        for d in diags
        for st in d.status
    }


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    """Record the publisher's stream with both stamp modes; yield the bags and the logs."""
    from diagnostic_msgs.msg import DiagnosticArray

    out = {mode: tmp_path_factory.mktemp(mode) for mode in ("receive", "header")}
    procs = {}
    rclpy.init()
    node = rclpy.create_node("test_recorder_node")
    diags: list[Any] = []
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    spin = lambda: rclpy.spin_once(node, timeout_sec=0.05)  # noqa: E731
    logs: dict[str, str] = {}
    try:
        with (
            peer_process(NODE, *_ros_args(out["receive"], "receive"), ready=" up") as rec_a,
            peer_process(NODE, *_ros_args(out["header"], "header"), ready=" up") as rec_b,
        ):
            procs = {"receive": rec_a, "header": rec_b}
            with peer_process(__file__, "publish", "2", ready="published", timeout=30):
                # Both recorders have counted everything (diagnostics at 1 Hz) before Ctrl-C.
                assert wait_for(
                    lambda: (
                        sum(COUNTS.items() <= c.items() for c in _latest_counts(diags).values())
                        == 2
                    ),
                    spin,
                    15,
                ), _latest_counts(diags)
        for mode, proc in procs.items():
            assert proc.stdout is not None
            logs[mode] = proc.stdout.read()
            assert proc.returncode == 0, logs[mode]
    finally:
        node.destroy_node()
        rclpy.shutdown()
    bags = {mode: next(out[mode].iterdir()) for mode in out}
    yield {"bags": bags, "logs": logs}


def _ros_args(out: Path, stamp: str) -> list[str]:
    return [
        "--ros-args",
        "-r",
        f"__node:=bag_recorder_{stamp}",
        "-p",
        f"output_dir:={out}",
        "-p",
        f"stamp:={stamp}",
        "-p",
        "discovery_period:=0.05",
    ]


def _rclpy_messages(bag: Path) -> dict[str, list[tuple[int, Any]]]:
    """(log time, rclpy-decoded message) per topic, in file order, via the project reader."""
    from rclpy.serialization import deserialize_message

    from balance_estimators.bags.reader import BagReader

    out: dict[str, list[tuple[int, Any]]] = {t: [] for t in TOPICS}
    for m in BagReader(bag).messages(raw=True):
        out[m.topic].append((m.stamp_ns, deserialize_message(m.msg, TOPICS[m.topic])))
    return out


def test_every_message_is_recorded_unchanged(recording: dict[str, Any]) -> None:
    """All 410 published messages are in the bag, in publish order per topic, and decode
    (rclpy's own CDR decoder on the recorded bytes) to exactly what was published."""
    for bag in recording["bags"].values():
        got = _rclpy_messages(bag)
        for topic, n in COUNTS.items():
            assert len(got[topic]) == n, (bag, topic)
            for i, (_, msg) in enumerate(got[topic]):
                assert msg == expected(topic, i), (topic, i)


def test_bag_reads_back_with_rosbags_and_mcap(recording: dict[str, Any]) -> None:
    """rosbags' AnyReader and mcap + mcap_ros2 read every message, equal to what was sent."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    bag = recording["bags"]["receive"]
    with AnyReader([bag]) as reader:
        by_rosbags: dict[str, list[Any]] = {t: [] for t in TOPICS}
        for conn, _, raw in reader.messages():
            by_rosbags[conn.topic].append(_plain(reader.deserialize(raw, conn.msgtype)))
    by_mcap: dict[str, list[Any]] = {t: [] for t in TOPICS}
    with next(bag.glob("*.mcap")).open("rb") as stream:
        for _, channel, _, msg in make_reader(
            stream, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages(log_time_order=False):
            by_mcap[channel.topic].append(_plain(msg))
    for topic, n in COUNTS.items():
        want = [_plain(expected(topic, i)) for i in range(n)]
        assert by_rosbags[topic] == want, topic
        assert by_mcap[topic] == want, topic


def test_metadata_counts_qos_and_bag_name(recording: dict[str, Any]) -> None:
    """metadata.yaml (written on Ctrl-C) has the per-topic counts and each publisher's offered
    QoS (reliable, volatile; best effort for /foot_contacts, which the recorder therefore
    subscribed best effort), and each MCAP channel's offered_qos_profiles string holds the
    same profiles; the bag is <output_dir>/balance_<YYYY_MM_DD-HH_MM_SS>."""
    import yaml
    from mcap.reader import make_reader

    bag = recording["bags"]["receive"]
    assert re.fullmatch(r"balance_\d{4}_\d\d_\d\d-\d\d_\d\d_\d\d", bag.name)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == sum(COUNTS.values())
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {t: topics[t]["message_count"] for t in COUNTS} == COUNTS
    for t in COUNTS:
        (qos,) = topics[t]["topic_metadata"]["offered_qos_profiles"]
        reliability = "best_effort" if t == BEST_EFFORT else "reliable"
        assert (qos["reliability"], qos["durability"]) == (reliability, "volatile"), t
    with next(bag.glob("*.mcap")).open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {c.topic: c.metadata["offered_qos_profiles"] for c in summary.channels.values()}
    for t in COUNTS:
        assert yaml.safe_load(channels[t]) == topics[t]["topic_metadata"]["offered_qos_profiles"]
    assert "bag closed" in recording["logs"]["receive"]
    assert (
        f"subscribed {BEST_EFFORT} (balance_msgs/msg/FootContacts, 1 publisher(s), best effort)"
        in recording["logs"]["receive"]
    )


def test_log_time_is_reception_or_header_stamp(recording: dict[str, Any]) -> None:
    """stamp:=header logs each message at its header stamp (exactly); stamp:=receive at its
    reception time: wall-clock now, spaced by the 5 ms publish period (median within 1 ms)."""
    header = _rclpy_messages(recording["bags"]["header"])
    for topic in ("/joint_states", "/base_odom"):
        assert [t for t, _ in header[topic]] == [T0_NS + i * PERIOD_NS for i in range(N_STATES)]
    received = _rclpy_messages(recording["bags"]["receive"])
    stamps = np.array([t for t, _ in received["/joint_states"]])
    assert abs(stamps[-1] * 1e-9 - time.time()) < 120.0
    assert np.all(np.diff(stamps) > 0)
    assert abs(np.median(np.diff(stamps)) - PERIOD_NS) < 1_000_000


def test_recorder_that_saw_nothing_leaves_no_bag(tmp_path: Path) -> None:
    """With no publisher of any recorded topic, the recorder comes up, ends on Ctrl-C with
    exit code 0 and creates no (empty) bag directory."""
    with peer_process(NODE, *_ros_args(tmp_path, "receive"), ready=" up") as proc:
        time.sleep(0.3)  # a few discovery periods
    assert proc.returncode == 0
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_dir_is_a_configuration_error(tmp_path: Path) -> None:
    """output_dir under a regular file: once a recorded topic has a publisher, the bag cannot
    be created and the recorder ends with exit code 2 and one line naming the bag, no
    traceback."""
    from geometry_msgs.msg import WrenchStamped

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    rclpy.init()
    node = rclpy.create_node("test_recorder_unwritable")
    try:
        with peer_process(NODE, *_ros_args(blocker / "bags", "receive"), ready=" up") as proc:
            node.create_publisher(WrenchStamped, "/sim/push", 10)
            spin = lambda: rclpy.spin_once(node, timeout_sec=0.05)  # noqa: E731
            assert wait_for(lambda: proc.poll() is not None, spin, 20)
            assert proc.stdout is not None
            out = proc.stdout.read()
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert proc.returncode == 2, out
    assert "cannot record into" in out and "a_file" in out and "Traceback" not in out


if __name__ == "__main__":
    if sys.argv[1:2] == ["publish"]:
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        publish_main(int(sys.argv[2]))

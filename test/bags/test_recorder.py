"""BagRecorder: topics added with their offered QoS, closing as a context manager."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.rosbag2 import Reader

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.qos import RELIABLE_QOS, SENSOR_DATA_QOS, make_qos
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder

JS = TOPIC_TYPES["/joint_states"]
# What the recorder node stores for a discovered publisher: discovery reports history
# "unknown" and depth 0 (rosbag2 Jazzy records the same), here a transient-local one.
DISCOVERED = make_qos(depth=0, reliable=True, transient_local=True)._replace(
    history=QosHistory.UNKNOWN
)


def _channel_qos(mcap_path: Path) -> dict[str, list[dict]]:
    """Topic → the MCAP channel's ``offered_qos_profiles`` string, parsed as YAML."""
    with mcap_path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return {
        c.topic: yaml.safe_load(c.metadata["offered_qos_profiles"])
        for c in summary.channels.values()
    }


def _yaml_qos(bag: Path) -> dict[str, list[dict]]:
    """Topic → ``offered_qos_profiles`` of metadata.yaml."""
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in info["topics_with_message_count"]
    }


def test_add_topic_stores_the_offered_profiles_in_channel_and_metadata_yaml(
    tmp_path: Path,
) -> None:
    """add_topic with two publishers' profiles (one best effort, one reliable transient-local
    as discovery reports it): both land, in order, in the MCAP channel's
    offered_qos_profiles string and in metadata.yaml, policies by name (rosbag2 v9);
    rosbags reads the same profiles back; messages written afterwards use that topic."""
    path = tmp_path / "qos"
    profiles = [SENSOR_DATA_QOS, DISCOVERED]
    with BagRecorder(path) as rec:
        info = rec.add_topic("/joint_states", JS, profiles)
        assert info.qos == tuple(profiles) and info.count == 0
        rec.write("/joint_states", JS, 10, {})
        rec.write("/joint_states", JS, 20, {})
    want = [
        {"history": "keep_last", "depth": 5, "reliability": "best_effort"},
        {"history": "unknown", "depth": 0, "reliability": "reliable"},
    ]
    durability = ["volatile", "transient_local"]
    for stored in (
        _channel_qos(path / "qos_0.mcap")["/joint_states"],
        _yaml_qos(path)["/joint_states"],
    ):
        assert len(stored) == 2
        for got, expected, dur in zip(stored, want, durability, strict=True):
            assert {k: got[k] for k in expected} == expected
            assert got["durability"] == dur
            assert got["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    with Reader(path) as reader:
        (conn,) = reader.connections
        assert conn.msgcount == 2
        got_qos = conn.ext.offered_qos_profiles
        assert [q.reliability for q in got_qos] == [
            QosReliability.BEST_EFFORT,
            QosReliability.RELIABLE,
        ]
        assert got_qos[1].durability == QosDurability.TRANSIENT_LOCAL


def test_add_topic_defaults_and_first_registration_wins(tmp_path: Path) -> None:
    """Without profiles add_topic uses the constructor's override, else the project's
    default (sensor data for /joint_states); adding a topic again (or writing to it) keeps
    the profiles it was added with."""
    path = tmp_path / "defaults"
    with BagRecorder(path, qos={"/base_odom": [RELIABLE_QOS]}) as rec:
        rec.add_topic("/joint_states", JS)
        rec.add_topic("/base_odom", TOPIC_TYPES["/base_odom"])
        rec.add_topic("/joint_states", JS, [RELIABLE_QOS])
        rec.write("/joint_states", JS, 1, {})
    stored = _channel_qos(path / "defaults_0.mcap")
    assert [q["reliability"] for q in stored["/joint_states"]] == ["best_effort"]
    assert [q["reliability"] for q in stored["/base_odom"]] == ["reliable"]


def test_add_topic_refuses_a_wrong_type(tmp_path: Path) -> None:
    """A project topic with another type than TOPIC_TYPES, or a topic added again with
    another type: BagError naming the expected type; the bag stays consistent."""
    with BagRecorder(tmp_path / "wrong") as rec:
        with pytest.raises(BagError, match="sensor_msgs/msg/JointState"):
            rec.add_topic("/joint_states", "nav_msgs/msg/Odometry")
        rec.add_topic("/n", "std_msgs/msg/UInt32")
        with pytest.raises(BagError, match="was added as std_msgs/msg/UInt32"):
            rec.add_topic("/n", "std_msgs/msg/Int32")
        with pytest.raises(BagError, match="was added as std_msgs/msg/UInt32"):
            rec.write("/n", "std_msgs/msg/Int32", 0, {"data": 1})
        assert set(rec.topics) == {"/n"}


def test_with_block_closes_the_bag_also_on_error(tmp_path: Path) -> None:
    """``with BagRecorder(...) as rec`` yields the recorder; an exception in the block
    propagates and the bag is still finished: metadata.yaml written, what was recorded
    before the error readable."""
    path = tmp_path / "aborted"
    with pytest.raises(RuntimeError, match="controller crashed"), BagRecorder(path) as rec:
        assert isinstance(rec, BagRecorder)
        rec.write("/joint_states", JS, 5, {})
        raise RuntimeError("controller crashed")
    assert (path / "metadata.yaml").is_file()
    with Reader(path) as reader:
        assert reader.message_count == 1

"""The rosbag2-layout MCAP writer: round trips through two independent readers, metadata."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import build_message, message_to_dict
from balance_estimators.bags.qos import SENSOR_DATA_QOS
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder
from balance_estimators.bags.typestore import balance_typestore, message_definition, type_hash
from balance_estimators.bags.writer import METADATA_VERSION, BagWriter

ALL_TYPES = sorted(
    {
        *TOPIC_TYPES.values(),
        "balance_msgs/msg/BalancePoint",
        "balance_msgs/msg/FootContact",
    }
)


def _topic(msgtype: str) -> str:
    return "/rt/" + msgtype.replace("/msg/", "_").replace("/", "_")


@pytest.fixture
def roundtrip_bag(
    tmp_path: Path, rng: np.random.Generator, make_message: Callable[..., dict[str, Any]]
) -> tuple[Path, dict[str, list]]:
    """A bag with 3 random messages of every project message type, and what was written."""
    written: dict[str, list] = {}
    path = tmp_path / "roundtrip"
    with BagWriter(path, custom_data={"robot_model": "biped"}) as bag:
        for i in range(3):
            for msgtype in ALL_TYPES:
                data = make_message(msgtype, rng)
                bag.write(_topic(msgtype), msgtype, 1_000 + 10 * i, data)
                expected = message_to_dict(build_message(msgtype, data))
                written.setdefault(_topic(msgtype), []).append(expected)
    return path, written


def test_roundtrip_rosbags_anyreader(
    roundtrip_bag: tuple[Path, dict[str, list]], to_plain: Callable[[Any], Any]
) -> None:
    """Every message type read back with rosbags' AnyReader equals what was written."""
    path, written = roundtrip_bag
    got: dict[str, list] = {}
    with AnyReader([path], default_typestore=balance_typestore()) as reader:
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(to_plain(reader.deserialize(raw, conn.msgtype)))
    assert got == written


def test_roundtrip_mcap_ros2_decoder(
    roundtrip_bag: tuple[Path, dict[str, list]], to_plain: Callable[[Any], Any]
) -> None:
    """Decoding with mcap + mcap_ros2 (from the schemas in the file alone) gives the same data."""
    path, written = roundtrip_bag
    got: dict[str, list] = {}
    with (path / "roundtrip_0.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages():
            got.setdefault(channel.topic, []).append(to_plain(decoded))
    assert got == written


def test_rosbag2_reader_sees_topics_counts_and_qos(
    roundtrip_bag: tuple[Path, dict[str, list]],
) -> None:
    """rosbags' rosbag2 Reader parses metadata.yaml: counts, types, hashes, QoS, distro."""
    path, written = roundtrip_bag
    with Reader(path) as reader:
        assert reader.message_count == sum(len(v) for v in written.values())
        assert reader.ros_distro == "jazzy"
        assert reader.storage.metadata.custom["robot_model"] == "biped"
        for conn in reader.connections:
            assert conn.msgcount == 3
            assert conn.digest == type_hash(conn.msgtype)
            assert len(conn.ext.offered_qos_profiles) == 1


def test_metadata_yaml_is_rosbag2_jazzy_v9(tmp_path: Path) -> None:
    """metadata.yaml has rosbag2 v9's keys, the _0.mcap file, times, counts and QoS by name."""
    path = tmp_path / "meta"
    with BagRecorder(path) as rec:
        rec.write("/clock", "rosgraph_msgs/msg/Clock", 2_000_000_000, {"clock": 2_000_000_000})
        rec.write("/clock", "rosgraph_msgs/msg/Clock", 2_500_000_000, {"clock": 2_500_000_000})
        rec.write("/joint_states", "sensor_msgs/msg/JointState", 2_100_000_000, {})
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == METADATA_VERSION == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["relative_file_paths"] == ["meta_0.mcap"]
    assert (path / "meta_0.mcap").is_file()
    assert info["starting_time"] == {"nanoseconds_since_epoch": 2_000_000_000}
    assert info["duration"] == {"nanoseconds": 500_000_000}
    assert info["message_count"] == 3
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["files"] == [
        {
            "path": "meta_0.mcap",
            "starting_time": {"nanoseconds_since_epoch": 2_000_000_000},
            "duration": {"nanoseconds": 500_000_000},
            "message_count": 3,
        }
    ]
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/clock"]["message_count"] == 2
    js = topics["/joint_states"]["topic_metadata"]
    assert js["type"] == "sensor_msgs/msg/JointState"
    assert js["serialization_format"] == "cdr"
    assert js["type_description_hash"].startswith("RIHS01_")
    (qos,) = js["offered_qos_profiles"]
    assert qos["history"] == "keep_last" and qos["depth"] == SENSOR_DATA_QOS.depth
    assert qos["reliability"] == "best_effort" and qos["durability"] == "volatile"
    assert set(qos) == {
        "history",
        "depth",
        "reliability",
        "durability",
        "deadline",
        "lifespan",
        "liveliness",
        "liveliness_lease_duration",
        "avoid_ros_namespace_conventions",
    }


def test_mcap_file_profile_schemas_channels_and_zstd_chunks(tmp_path: Path) -> None:
    """The MCAP file: ros2 profile, ros2msg schemas with full definitions, cdr channels with
    QoS + type hash metadata, zstd chunks, rosbag2 metadata record, CRCs valid."""
    path = tmp_path / "zstd"
    with BagRecorder(path) as rec:
        for i in range(200):
            rec.write(
                "/foot_contacts",
                "balance_msgs/msg/FootContacts",
                i * 1_000_000,
                {"header": {"stamp": i * 1_000_000}, "feet": [{"name": "left_foot"}] * 2},
            )
    mcap_path = path / "zstd_0.mcap"
    with mcap_path.open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 200
        assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert all(c.compressed_size < c.uncompressed_size for c in summary.chunk_indexes)
        (schema,) = summary.schemas.values()
        assert schema.encoding == "ros2msg"
        assert schema.name == "balance_msgs/msg/FootContacts"
        text = schema.data.decode()
        assert text == message_definition("balance_msgs/msg/FootContacts")
        for dep in ("balance_msgs/FootContact", "geometry_msgs/Wrench", "std_msgs/Header"):
            assert f"{'=' * 80}\nMSG: {dep}\n" in text
        (channel,) = summary.channels.values()
        assert channel.message_encoding == "cdr"
        assert channel.metadata["topic_type_hash"] == type_hash("balance_msgs/msg/FootContacts")
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["depth"] == 5
        (meta,) = list(reader.iter_metadata())
        assert meta.name == "rosbag2" and meta.metadata["ROS_DISTRO"] == "jazzy"
        assert yaml.safe_load(meta.metadata["serialized_metadata"])["version"] == 9
    with mcap_path.open("rb") as stream:
        assert sum(1 for _ in StreamReader(stream, validate_crcs=True).records) > 0


def test_balance_msgs_definition_is_the_repo_msg_text() -> None:
    """balance_msgs schemas carry the .msg files verbatim (comments, constants), as rosbag2."""
    text = message_definition("balance_msgs/msg/BalanceEstimate")
    assert text.startswith("# Every balance point")
    assert "uint8 STANCE_DOUBLE=3" in text
    assert "\nMSG: balance_msgs/BalancePoint\n" in text
    assert "uint8 STATUS_DISABLED=8" in text


def test_write_raw_matches_write(tmp_path: Path) -> None:
    """Forwarding serialized CDR (what a ROS subscription hands over) stores the same bytes."""
    store = balance_typestore()
    data = {"header": {"stamp": 5, "frame_id": "world"}, "name": ["a"], "position": [1.5]}
    cdr = store.serialize_cdr(
        build_message("sensor_msgs/msg/JointState", data), "sensor_msgs/msg/JointState"
    )
    path = tmp_path / "raw"
    with BagRecorder(path) as rec:
        rec.write_raw("/joint_states", "sensor_msgs/msg/JointState", 5, cdr)
        rec.write("/joint_states", "sensor_msgs/msg/JointState", 6, data)
    with (path / "raw_0.mcap").open("rb") as stream:
        payloads = [m.data for _, _, m in make_reader(stream).iter_messages()]
    assert payloads == [bytes(cdr), bytes(cdr)]


def test_writer_refuses_existing_directory(tmp_path: Path) -> None:
    """A bag is never overwritten: an existing path is a BagError naming it."""
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path)


def test_recorder_rejects_wrong_type_on_a_project_topic(tmp_path: Path) -> None:
    """Recording /joint_states with another type is refused with the expected type named."""
    with (
        BagRecorder(tmp_path / "wrong") as rec,
        pytest.raises(BagError, match="sensor_msgs/msg/JointState"),
    ):
        rec.write("/joint_states", "nav_msgs/msg/Odometry", 0, {})


def test_close_without_messages_gives_a_valid_empty_bag(tmp_path: Path) -> None:
    """An empty recording still closes into a bag rosbags can open (0 messages)."""
    path = tmp_path / "empty"
    BagRecorder(path).close()
    with Reader(path) as reader:
        assert reader.message_count == 0


def _shape(value: Any) -> Any:
    """The key structure of a YAML document (types of leaves)."""
    if isinstance(value, dict):
        return {k: _shape(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_shape(v) for v in value[:1]]
    return type(value).__name__


def test_metadata_has_the_structure_rosbags_writes_for_version_9(tmp_path: Path) -> None:
    """Against rosbags' own rosbag2 Writer (a conformant implementation) writing the same
    topic at version 9: the same keys, nesting and leaf types in metadata.yaml."""
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as RosbagsWriter

    store = balance_typestore()
    msg = build_message("rosgraph_msgs/msg/Clock", {"clock": 5})
    theirs = tmp_path / "theirs"
    with RosbagsWriter(theirs, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.set_custom_data("robot_model", "biped")
        conn = writer.add_connection(
            "/clock",
            "rosgraph_msgs/msg/Clock",
            typestore=store,
            offered_qos_profiles=[SENSOR_DATA_QOS],
        )
        writer.write(conn, 5, store.serialize_cdr(msg, "rosgraph_msgs/msg/Clock"))
    ours = tmp_path / "ours"
    with BagWriter(ours, custom_data={"robot_model": "biped"}) as bag:
        bag.add_topic("/clock", "rosgraph_msgs/msg/Clock", [SENSOR_DATA_QOS])
        bag.write("/clock", "rosgraph_msgs/msg/Clock", 5, msg)
    a = yaml.safe_load((theirs / "metadata.yaml").read_text())
    b = yaml.safe_load((ours / "metadata.yaml").read_text())
    assert b["rosbag2_bagfile_information"]["custom_data"].pop("recorded_by")
    assert _shape(a) == _shape(b)
    qa = a["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"]
    qb = b["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"]
    assert qa == qb  # same QoS serialization, same type hash


def test_qos_override_and_ordered_buffer(tmp_path: Path) -> None:
    """A per-topic QoS override reaches metadata.yaml; OrderedBuffer writes in stamp order
    (equal stamps in arrival order) whatever order messages arrived in."""
    from balance_estimators.bags.qos import RELIABLE_QOS
    from balance_estimators.bags.recorder import OrderedBuffer

    path = tmp_path / "ordered"
    buffer = OrderedBuffer()
    for stamp, value in ((30, 3), (10, 1), (20, 2), (10, 4)):
        buffer.write("/n", "std_msgs/msg/UInt32", stamp, {"data": value})
    with BagRecorder(path, qos={"/n": [RELIABLE_QOS]}) as rec:
        buffer.flush(rec)
    assert len(buffer) == 0
    with Reader(path) as reader:
        (conn,) = reader.connections
        assert conn.ext.offered_qos_profiles == [RELIABLE_QOS]
        store = balance_typestore()
        data = [
            (t, store.deserialize_cdr(raw, "std_msgs/msg/UInt32").data)
            for _, t, raw in reader.messages()
        ]
    assert data == [(10, 1), (10, 4), (20, 2), (30, 3)]

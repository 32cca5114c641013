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
    assert list(qos) == _QOS_KEYS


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


# -- rosbag2 Jazzy compatibility, field by field -----------------------------------------
# Each assertion below names the rosbag2 (Jazzy, 0.26.x, github.com/ros2/rosbag2) source that
# reads or writes the field, so a mismatch points at the line of rosbag2 it would break:
#   [mcap]   rosbag2_storage_mcap/src/mcap_storage.cpp (open_impl, create_topic,
#            write_lock_free, update_metadata, read_metadata, set_read_order)
#   [yaml]   rosbag2_storage/include/rosbag2_storage/yaml.hpp (convert<BagMetadata>,
#            convert<TopicMetadata>, convert<FileInformation>; v9 QoS as a sequence)
#   [qos]    rosbag2_storage/src/rosbag2_storage/qos.cpp (convert<rclcpp::QoS>::encode/decode,
#            serialize_rclcpp_qos_vector, version 9: policies by rmw name)
#   [io]     rosbag2_storage/include/rosbag2_storage/metadata_io_impl.hpp (metadata_filename)
#            and rosbag2_storage/src/rosbag2_storage/metadata_io.cpp (root key)
#   [writer] rosbag2_cpp/src/rosbag2_cpp/writers/sequential_writer.cpp (format_storage_uri,
#            init_metadata: relative paths stripped of the bag directory)
#   [msgdef] rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp
#            (delimiter, get_full_text: "ros2msg")

# rmw_qos_*_policy_to_str names (rmw/qos_string_conversions.h) plus rosbag2's "unknown" [qos]
_RMW_NAMES = {
    "history": {"system_default", "keep_last", "keep_all", "unknown"},
    "reliability": {"system_default", "reliable", "best_effort", "best_available", "unknown"},
    "durability": {"system_default", "transient_local", "volatile", "best_available", "unknown"},
    "liveliness": {
        "system_default",
        "automatic",
        "manual_by_topic",
        "best_available",
        "unknown",
    },
}
_QOS_KEYS = [  # convert<rclcpp::QoS>::encode, in its order [qos]
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
]


def _decode_qos_v9(node: Any) -> None:
    """What convert<std::vector<rclcpp::QoS>>::decode(version 9) needs of each profile [qos]."""
    assert isinstance(node, list)  # "if (!node.IsSequence()) return false"
    for profile in node:
        assert list(profile) == _QOS_KEYS
        for policy, names in _RMW_NAMES.items():
            # a string: an int would make rosbag2 assume version 8 (auto-detection)
            assert profile[policy] in names, (policy, profile[policy])
        assert isinstance(profile["depth"], int) and profile["depth"] >= 0
        for duration in ("deadline", "lifespan", "liveliness_lease_duration"):
            assert set(profile[duration]) == {"sec", "nsec"}  # convert<rmw_time_t> (uint64)
            assert all(isinstance(v, int) and v >= 0 for v in profile[duration].values())
        assert isinstance(profile["avoid_ros_namespace_conventions"], bool)


def _uint(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _decode_bag_metadata(info: dict[str, Any]) -> None:
    """convert<BagMetadata>::decode at version 9: every key it reads, with the type it
    reads it as (yaml-cpp throws on a missing key or a failed conversion) [yaml]."""
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"  # MCAPStorage::get_storage_identifier [mcap]
    assert _uint(info["duration"]["nanoseconds"])  # convert<std::chrono::nanoseconds>
    assert _uint(info["starting_time"]["nanoseconds_since_epoch"])  # convert<time_point>
    assert _uint(info["message_count"])
    for entry in info["topics_with_message_count"]:  # convert<TopicInformation>
        meta = entry["topic_metadata"]
        assert set(meta) == {
            "name",
            "type",
            "serialization_format",
            "offered_qos_profiles",
            "type_description_hash",  # version >= 7
        }
        assert meta["type"].count("/") == 2 and "/msg/" in meta["type"]  # pkg/msg/Type
        assert meta["serialization_format"] == "cdr"
        _decode_qos_v9(meta["offered_qos_profiles"])  # version >= 9: a sequence, not a string
        assert meta["type_description_hash"].startswith("RIHS01_")
        assert _uint(entry["message_count"])
    assert all(isinstance(p, str) for p in info["relative_file_paths"])
    assert info["compression_format"] == "" and info["compression_mode"] == ""  # version >= 3
    for file in info["files"]:  # version >= 5, convert<FileInformation>
        assert set(file) == {"path", "starting_time", "duration", "message_count"}
        assert _uint(file["starting_time"]["nanoseconds_since_epoch"])
        assert _uint(file["duration"]["nanoseconds"]) and _uint(file["message_count"])
    custom = info["custom_data"]  # version >= 6: a map, each value read as<std::string>
    assert isinstance(custom, dict) and all(isinstance(v, str) for v in custom.values())
    assert info["ros_distro"] == "jazzy"  # version >= 8
    # encode's keys, in its order (what `ros2 bag record` writes; order is cosmetic)
    assert list(info) == [
        "version",
        "storage_identifier",
        "duration",
        "starting_time",
        "message_count",
        "topics_with_message_count",
        "compression_format",
        "compression_mode",
        "relative_file_paths",
        "files",
        "custom_data",
        "ros_distro",
    ]


def test_bag_matches_rosbag2_jazzy_field_by_field(tmp_path: Path) -> None:
    """A bag with a standard type, a balance_msgs type and two publishers' QoS on one topic:
    directory and file names, metadata.yaml and the MCAP file match what rosbag2 Jazzy
    writes and what its readers (metadata.yaml decode, MCAP plugin) require, each field
    checked against the rosbag2 source cited next to it."""
    path = tmp_path / "jazzy"
    with BagRecorder(path, custom_data={"robot_model": "biped"}) as rec:
        rec.add_topic("/joint_states", "sensor_msgs/msg/JointState", [SENSOR_DATA_QOS] * 2)
        for i in range(3):
            rec.write("/joint_states", "sensor_msgs/msg/JointState", 1_000 + i, {})
            feet = {"header": {"stamp": 1_000 + i}, "feet": [{"name": "left_foot"}]}
            rec.write("/foot_contacts", "balance_msgs/msg/FootContacts", 1_000 + i, feet)
    # [io] metadata.yaml under the root key; [writer] <bag>_0 + ".mcap" (FILE_EXTENSION [mcap])
    assert sorted(p.name for p in path.iterdir()) == ["jazzy_0.mcap", "metadata.yaml"]
    doc = yaml.safe_load((path / "metadata.yaml").read_text())
    assert list(doc) == ["rosbag2_bagfile_information"]
    info = doc["rosbag2_bagfile_information"]
    _decode_bag_metadata(info)
    # [writer] init_metadata: strip_parent_path → names relative to the bag directory
    assert info["relative_file_paths"] == ["jazzy_0.mcap"]
    assert [f["path"] for f in info["files"]] == ["jazzy_0.mcap"]
    assert info["message_count"] == 6 and info["files"][0]["message_count"] == 6

    with (path / "jazzy_0.mcap").open("rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        messages = list(reader.iter_messages(log_time_order=False))
        (record,) = list(reader.iter_metadata())
    assert header.profile == "ros2"  # McapWriterOptions("ros2") [mcap]
    assert summary is not None
    # read_metadata: statistics().value() (a missing Statistics record throws) [mcap]
    assert summary.statistics is not None and summary.statistics.message_count == 6
    assert sorted(summary.statistics.channel_message_counts.values()) == [3, 3]
    # set_read_order(ReceivedTimestamp), what `ros2 bag play` asks for, needs message
    # indexes (message_indexes_present) [mcap]
    assert all(c.message_index_length > 0 for c in summary.chunk_indexes)
    # read_metadata finds the "rosbag2" record through the summary's metadata index [mcap]
    assert [m.name for m in summary.metadata_indexes] == ["rosbag2"]
    for schema in summary.schemas.values():  # create_topic [mcap], get_full_text [msgdef]
        assert schema.encoding == "ros2msg"
        assert schema.data.decode() == message_definition(schema.name)
    assert {s.name for s in summary.schemas.values()} == {
        "sensor_msgs/msg/JointState",  # schema.name = topic type, "pkg/msg/Type" [mcap]
        "balance_msgs/msg/FootContacts",
    }
    # dependency block: "\n" + 80 "=" + "\nMSG: " + "pkg/Type" + "\n" [msgdef]
    assert "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n" in message_definition(
        "sensor_msgs/msg/JointState"
    )
    by_topic = {c.topic: c for c in summary.channels.values()}
    for topic, channel in by_topic.items():  # create_topic [mcap]
        assert channel.message_encoding == "cdr"
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        schema_name = summary.schemas[channel.schema_id].name
        assert channel.metadata["topic_type_hash"] == type_hash(schema_name)
        # serialize_rclcpp_qos_vector(profiles, 9): a YAML string of the v9 sequence [qos]
        profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        _decode_qos_v9(profiles)
        meta = next(
            t["topic_metadata"]
            for t in info["topics_with_message_count"]
            if t["topic_metadata"]["name"] == topic
        )
        assert profiles == meta["offered_qos_profiles"]
    assert len(yaml.safe_load(by_topic["/joint_states"].metadata["offered_qos_profiles"])) == 2
    # write_lock_free: logTime = recv_timestamp, publishTime = send_timestamp [mcap]
    assert sorted(m.log_time for _, _, m in messages) == [1000, 1000, 1001, 1001, 1002, 1002]
    assert all(m.publish_time == m.log_time for _, _, m in messages)
    # update_metadata writes, read_metadata decodes: record "rosbag2", key
    # "serialized_metadata" = the BagMetadata node itself (no root key) [mcap]
    assert record.name == "rosbag2"
    assert yaml.safe_load(record.metadata["serialized_metadata"]) == info
    # ROS_DISTRO: read if present (pre-v8 bags); harmless extra key for Jazzy [mcap]
    assert record.metadata.get("ROS_DISTRO", "jazzy") == "jazzy"


SAMPLE_BAGS = sorted(p.parent for p in (Path(__file__).parents[2] / "bags").glob("*/metadata.yaml"))


@pytest.mark.parametrize("bag", SAMPLE_BAGS, ids=[b.name for b in SAMPLE_BAGS])
def test_sample_bags_decode_as_rosbag2_jazzy(bag: Path) -> None:
    """Every shipped sample bag: metadata.yaml passes convert<BagMetadata>::decode's checks
    (above), names its one <bag>_0.mcap, and that file's channels carry the same v9 QoS and
    type hashes, its rosbag2 record the same metadata."""
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    _decode_bag_metadata(info)
    assert info["relative_file_paths"] == [f"{bag.name}_0.mcap"]
    with (bag / f"{bag.name}_0.mcap").open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        (record,) = list(reader.iter_metadata())
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == info["message_count"]
    topics = {
        t["topic_metadata"]["name"]: t["topic_metadata"] for t in info["topics_with_message_count"]
    }
    for channel in summary.channels.values():
        meta = topics[channel.topic]
        assert summary.schemas[channel.schema_id].name == meta["type"]
        assert (
            yaml.safe_load(channel.metadata["offered_qos_profiles"]) == meta["offered_qos_profiles"]
        )
        assert channel.metadata["topic_type_hash"] == meta["type_description_hash"]
    assert yaml.safe_load(record.metadata["serialized_metadata"]) == info

"""The tolerant bag reader: damaged files keep their readable part, problems are named."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import Writer

from balance_estimators.bags.errors import BagError, BagFormatError, MissingTopicError
from balance_estimators.bags.reader import BagReader, read_all
from balance_estimators.bags.recorder import BagRecorder
from balance_estimators.bags.recording import load_recording
from balance_estimators.bags.writer import BagWriter
from balance_estimators.errors import BalanceError

N = 4000


def _clock_bag(path: Path, n: int = N) -> Path:
    """A bag of n /clock messages, 1 ms apart, several chunks."""
    with BagRecorder(path) as rec:
        for i in range(n):
            stamp = i * 1_000_000
            rec.write("/clock", "rosgraph_msgs/msg/Clock", stamp, {"clock": stamp})
            rec.write(
                "/joint_states",
                "sensor_msgs/msg/JointState",
                stamp,
                {
                    "name": [f"joint_{k}" for k in range(12)],
                    "position": [0.1 * k for k in range(12)],
                },
            )
    return path


def test_reads_directory_and_bare_mcap_file(tmp_path: Path) -> None:
    """A bag directory and its .mcap file alone give the same messages in time order."""
    bag = _clock_bag(tmp_path / "ok", 50)
    from_dir, problems = read_all(bag)
    from_file, _ = read_all(bag / "ok_0.mcap")
    assert problems == []
    assert [m.stamp_ns for m in from_dir] == [m.stamp_ns for m in from_file]
    clocks = [m for m in from_dir if m.topic == "/clock"]
    assert [m.msg.clock.nanosec for m in clocks] == [i * 1_000_000 for i in range(50)]


def test_truncated_file_keeps_the_readable_part(tmp_path: Path) -> None:
    """Cutting the MCAP file in half yields the messages before the cut and names the file."""
    bag = _clock_bag(tmp_path / "cut")
    mcap = bag / "cut_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    reader = BagReader(bag)
    messages = list(reader.messages())
    assert 0 < len(messages) < 2 * N
    stamps = [m.stamp_ns for m in messages if m.topic == "/clock"]
    assert stamps == [i * 1_000_000 for i in range(len(stamps))]  # a prefix, none garbled
    assert any("cut_0.mcap" in p and "truncated or corrupted" in p for p in reader.problems)


def test_corrupted_chunk_is_reported_not_decoded(tmp_path: Path) -> None:
    """Flipping bytes inside a compressed chunk ends reading there with a CRC/zstd problem."""
    bag = _clock_bag(tmp_path / "flip")
    mcap = bag / "flip_0.mcap"
    with mcap.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 2
    second = summary.chunk_indexes[1]
    data = bytearray(mcap.read_bytes())
    start = second.chunk_start_offset + second.chunk_length // 2
    data[start : start + 64] = bytes(64)
    mcap.write_bytes(bytes(data))
    reader = BagReader(bag)
    messages = list(reader.messages())
    first_count = summary.chunk_indexes[0].message_end_time // 1_000_000 + 1
    assert 2 * first_count - 2 <= len(messages) < 2 * N
    assert reader.problems and "flip_0.mcap" in reader.problems[0]


def test_not_an_mcap_file_raises_bag_format_error(tmp_path: Path) -> None:
    """A file that is not MCAP at all: BagFormatError (a BalanceError) naming the file."""
    bogus = tmp_path / "bogus.mcap"
    bogus.write_bytes(b"this is not an mcap file at all" * 10)
    with pytest.raises(BagFormatError, match=r"bogus\.mcap") as info:
        list(BagReader(bogus).messages())
    assert isinstance(info.value, BagError) and isinstance(info.value, BalanceError)


def test_missing_path_raises_bag_format_error(tmp_path: Path) -> None:
    """A path that does not exist is a BagFormatError saying what was expected."""
    with pytest.raises(BagFormatError, match="does not exist"):
        BagReader(tmp_path / "nope")


def test_unknown_type_is_decoded_from_the_bag_definition(tmp_path: Path) -> None:
    """A type foreign to the typestore is registered from the ros2msg schema in the bag."""
    path = tmp_path / "foreign.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema("other_msgs/msg/Ping", "ros2msg", b"uint32 count\n")
        channel = writer.register_channel("/ping", "cdr", schema)
        writer.add_message(channel, 7, b"\x00\x01\x00\x00" + (42).to_bytes(4, "little"), 7)
        writer.finish()
    reader = BagReader(path)
    (message,) = list(reader.messages())
    assert message.msg.count == 42
    assert any("other_msgs/msg/Ping" in p for p in reader.problems)


def test_unknown_type_without_definition_is_skipped_with_a_reason(tmp_path: Path) -> None:
    """An unknown type with no usable schema: its topic is skipped, the rest still read."""
    path = tmp_path / "mixed.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        bad = writer.register_schema("other_msgs/msg/Blob", "jsonschema", b"{}")
        good = writer.register_schema("std_msgs/msg/UInt32", "ros2msg", b"uint32 data\n")
        c_bad = writer.register_channel("/blob", "cdr", bad)
        c_good = writer.register_channel("/n", "cdr", good)
        payload = b"\x00\x01\x00\x00" + (5).to_bytes(4, "little")
        writer.add_message(c_bad, 1, payload, 1)
        writer.add_message(c_good, 2, payload, 2)
        writer.finish()
    reader = BagReader(path)
    messages = list(reader.messages())
    assert [m.topic for m in messages] == ["/n"]
    assert any("/blob" in p and "skipped" in p for p in reader.problems)


def test_other_definition_of_a_known_type_is_decoded_with_the_bags_own(tmp_path: Path) -> None:
    """A bag whose FootContacts definition differs from the repo's (other type hash) is
    decoded with the definition it carries, and flagged — never read with ours."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    old = "std_msgs/Header header\nuint8 count\n"  # an 'older' FootContacts
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(old, "balance_msgs/msg/FootContacts"))
    cls = store.types["balance_msgs/msg/FootContacts"]
    header = store.types["std_msgs/msg/Header"]
    time = store.types["builtin_interfaces/msg/Time"]
    payload = bytes(
        store.serialize_cdr(cls(header(time(1, 2), "world"), 7), "balance_msgs/msg/FootContacts")
    )
    path = tmp_path / "old.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema(
            "balance_msgs/msg/FootContacts",
            "ros2msg",
            (
                old + "=" * 80 + "\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\n"
                "string frame_id\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\nint32 sec\n"
                "uint32 nanosec\n"
            ).encode(),
        )
        channel = writer.register_channel(
            "/foot_contacts", "cdr", schema, {"topic_type_hash": "RIHS01_" + "0" * 64}
        )
        writer.add_message(channel, 5, payload, 5)
        writer.finish()
    reader = BagReader(path)
    (message,) = list(reader.messages())
    assert message.msg.count == 7 and not hasattr(message.msg, "feet")
    assert reader.topics["/foot_contacts"].foreign
    assert any("differs from this project's" in p for p in reader.problems)
    with pytest.raises(MissingTopicError, match="another definition"):
        load_recording(path)


def test_damaged_message_index_falls_back_to_walking_the_chunk(tmp_path: Path) -> None:
    """Message indexes are not CRC-protected: wrong offsets are detected and the chunk is
    read record by record instead, giving exactly the messages of the intact file."""
    bag = _clock_bag(tmp_path / "idx", 200)
    mcap = bag / "idx_0.mcap"
    intact = [(m.topic, m.stamp_ns, m.msg) for m in BagReader(bag).messages(raw=True)]
    with mcap.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    data = bytearray(mcap.read_bytes())
    for offset in summary.chunk_indexes[0].message_index_offsets.values():
        # record: opcode (1) + length (8) + channel id (2) + entries length (4) + entries
        entries = offset + 15
        data[entries + 8 : entries + 16] = (7).to_bytes(8, "little")  # first offset → 7
    mcap.write_bytes(bytes(data))
    damaged = [(m.topic, m.stamp_ns, m.msg) for m in BagReader(bag).messages(raw=True)]
    assert damaged == intact


def test_an_unreadable_metadata_file_is_a_problem_not_a_silent_loss(tmp_path: Path) -> None:
    """metadata.yaml that does not parse: the messages are read from the .mcap file and the
    problems say that the metadata (and its custom_data) was not used."""
    bag = _clock_bag(tmp_path / "meta", 20)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text() + "\n  broken: [unclosed\n")
    reader = BagReader(bag)
    assert sum(1 for _ in reader.messages(raw=True)) == 40
    assert reader.metadata is None and reader.custom_data == {}
    assert any("metadata.yaml: not a readable rosbag2 metadata file" in p for p in reader.problems)


def test_custom_data_that_is_not_a_mapping_is_ignored_and_named(tmp_path: Path) -> None:
    bag = tmp_path / "custom"
    with BagRecorder(bag, custom_data={"robot_model": "biped"}) as rec:
        rec.write("/clock", "rosgraph_msgs/msg/Clock", 0, {"clock": 0})
    meta = bag / "metadata.yaml"
    text = meta.read_text()
    assert "robot_model: biped" in text
    meta.write_text(text.replace("robot_model: biped", "- robot_model=biped").replace(
        "recorded_by: balance_estimation", "- recorded_by=balance_estimation"
    ))  # fmt: skip
    reader = BagReader(bag)
    assert reader.custom_data == {} and reader.metadata is not None
    assert any("custom_data is a list, expected a mapping" in p for p in reader.problems)


def _records(data: bytes) -> list[tuple[int, int]]:
    """(opcode, start) of the data section's top-level records, up to DataEnd."""
    out, pos = [], 8
    while pos < len(data):
        opcode, length = int(data[pos]), int.from_bytes(data[pos + 1 : pos + 9], "little")
        out.append((opcode, pos))
        if opcode == 0x0F:  # DataEnd
            break
        pos += 9 + length
    return out


def test_a_topic_added_mid_recording_survives_the_loss_of_the_summary(tmp_path: Path) -> None:
    """The recorder adds a topic when it discovers its publisher; its channel record goes
    into the chunk being written, its first message may come chunks later. A recorder killed
    before the summary: the channel is read from its chunk, every message is kept."""
    bag = tmp_path / "late"
    with BagWriter(bag, chunk_size=4096) as rec:
        for k in range(600):
            if k == 100:
                rec.add_topic("/sim/push", "geometry_msgs/msg/WrenchStamped")
            rec.write("/clock", "rosgraph_msgs/msg/Clock", k * 1_000_000, {"clock": k})
            if k in (300, 301):
                wrench = {"wrench": {"force": {"x": 10.0}}}
                rec.write("/sim/push", "geometry_msgs/msg/WrenchStamped", k * 1_000_000, wrench)
    mcap = bag / "late_0.mcap"
    data = mcap.read_bytes()
    data_end = next(start for opcode, start in _records(data) if opcode == 0x0F)
    mcap.write_bytes(data[:data_end])  # no DataEnd, no summary, no footer
    reader = BagReader(bag)
    topics = [m.topic for m in reader.messages(raw=True)]
    assert topics.count("/clock") == 600 and topics.count("/sim/push") == 2
    assert not any("never defined" in p for p in reader.problems)
    assert any("truncated" in p for p in reader.problems)


def test_a_file_cut_between_a_chunks_message_indexes_keeps_the_whole_chunk(
    tmp_path: Path,
) -> None:
    """Cut after the first of a chunk's message index records: the chunk itself is whole
    (CRC-checked), so all its messages are read, not only those of the indexed channel."""
    bag = tmp_path / "cut"
    with BagWriter(bag, chunk_size=2048) as writer:  # many chunks: the channels are known
        for k in range(300):
            writer.write("/clock", "rosgraph_msgs/msg/Clock", k, {"clock": k})
            names = {"name": ["a"], "position": [1.0]}
            writer.write("/joint_states", "sensor_msgs/msg/JointState", k, names)
    mcap = bag / "cut_0.mcap"
    data = mcap.read_bytes()
    indexes = [start for opcode, start in _records(data) if opcode == 0x07]
    mcap.write_bytes(data[: indexes[-1]])  # the last chunk keeps one of its two indexes
    reader = BagReader(bag)
    topics = [m.topic for m in reader.messages(raw=True)]
    assert topics.count("/clock") == 300 and topics.count("/joint_states") == 300
    assert any("truncated" in p for p in reader.problems)


@settings(max_examples=30, deadline=None)
@given(st.data())
def test_random_damage_never_escapes_as_another_exception(data: st.DataObject) -> None:
    """Whatever bytes are flipped or cut, reading either works (with problems listed) or
    raises a BagError — never another exception type."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        bag = _clock_bag(Path(tmp) / "fuzz", 300)
        mcap = bag / "fuzz_0.mcap"
        raw = bytearray(mcap.read_bytes())
        for _ in range(data.draw(st.integers(1, 4))):
            at = data.draw(st.integers(0, len(raw) - 1))
            raw[at] = data.draw(st.integers(0, 255))
        if data.draw(st.booleans()):
            raw = raw[: data.draw(st.integers(0, len(raw)))]
        mcap.write_bytes(bytes(raw))
        try:
            reader = BagReader(bag)
            messages = list(reader.messages())
            load_recording(bag)
        except BagError:
            return
        assert len(messages) <= 600

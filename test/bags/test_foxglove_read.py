"""Foxglove's own libraries read our bags: @mcap/core + @foxglove/rosmsg +
@foxglove/rosmsg2-serialization (tools/foxglove_read/read_bag.mjs, run with Node.js) decode
every message of every sample bag and of a fresh bag from the writer, and agree with the
Python readers on topics, counts, schema names, log times and decoded values."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import IndexType, Writer
from mcap_ros2.decoder import DecoderFactory

from balance_estimators.bags.messages import build_message
from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.typestore import balance_typestore
from balance_estimators.bags.writer import BagWriter

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "foxglove_read" / "read_bag.mjs"
SETUP = ROOT / "tools" / "setup_foxglove_read.sh"
TOL = 1e-12


def _sample_bags() -> list[Path]:
    """The committed sample bags' MCAP files (git-tracked; bags/demo_* are ignored outputs)."""
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z", "--", "bags/*/*.mcap"],
            cwd=ROOT,
            capture_output=True,
            check=True,
            text=True,
        ).stdout
        paths = [ROOT / p for p in listed.split("\0") if p]
    except (OSError, subprocess.CalledProcessError):  # an export without .git
        paths = [
            p for p in (ROOT / "bags").glob("*/*.mcap") if not p.parent.name.startswith("demo_")
        ]
    return sorted(p for p in paths if p.is_file())


SAMPLE_MCAPS = _sample_bags()

ReadBag = Callable[..., tuple[int, list[dict[str, Any]], str]]


@pytest.fixture(scope="module")
def read_bag() -> ReadBag:
    """Install tools/foxglove_read (idempotent) and return a runner of read_bag.mjs:
    ``run(*paths, flag="--messages") -> (exit code, one JSON result per file, stderr)``
    (flag: ``--messages``, ``--all-messages`` or None)."""
    setup = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, check=False)
    if setup.returncode != 0:
        pytest.fail(f"tools/setup_foxglove_read.sh failed:\n{setup.stdout}{setup.stderr}")
    node = shutil.which("node")
    assert node is not None

    def run(*paths: Path, flag: str | None = "--messages") -> tuple[int, list[dict[str, Any]], str]:
        proc = subprocess.run(
            [node, str(TOOL), *([flag] if flag else []), *map(str, paths)],
            capture_output=True,
            text=True,
            check=False,
            timeout=240,
        )
        return proc.returncode, [json.loads(line) for line in proc.stdout.splitlines()], proc.stderr

    return run


@pytest.fixture(scope="module")
def sample_results(read_bag: ReadBag) -> dict[str, tuple[int, dict[str, Any], str]]:
    """read_bag.mjs over all sample bags in one run: file name -> (exit code, result, stderr)."""
    code, results, stderr = read_bag(*SAMPLE_MCAPS)
    assert [r["file"] for r in results] == [str(p) for p in SAMPLE_MCAPS], stderr
    return {Path(r["file"]).name: (code, r, stderr) for r in results}


@dataclass
class _Topic:
    """What the Python ``mcap`` reader (+ mcap_ros2 decoding) sees on one topic."""

    schema: str
    count: int = 0
    first_log_time: int = 0
    last_log_time: int = 0
    raw: list[bytes] = field(default_factory=list)
    decoder: Callable[[bytes], Any] | None = None


def _python_view(mcap: Path, *, keep_all: bool = False) -> dict[str, _Topic]:
    """Topics, counts, log times and the first and last (or every) raw message of each topic,
    in log-time order, as the Python ``mcap`` reader lists them."""
    factory = DecoderFactory()
    topics: dict[str, _Topic] = {}
    last: dict[str, bytes] = {}
    with mcap.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            assert schema is not None
            topic = topics.get(channel.topic)
            if topic is None:
                topic = topics[channel.topic] = _Topic(schema.name, first_log_time=message.log_time)
                topic.decoder = factory.decoder_for(channel.message_encoding, schema)
                topic.raw.append(message.data)
            elif keep_all:
                topic.raw.append(message.data)
            else:
                last[channel.topic] = message.data
            topic.count += 1
            topic.last_log_time = message.log_time
    for name, data in last.items():
        topics[name].raw.append(data)
    return topics


def _mismatches(got: Any, want: Any, where: str = "") -> Iterator[str]:
    """Where the Foxglove-decoded JSON value differs from the Python-decoded plain value
    (floats to TOL; bools, ints and strings exactly)."""
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(got) != set(want):
            yield f"{where}: fields {sorted(got) if isinstance(got, dict) else got!r} != {sorted(want)}"
            return
        for key in want:
            yield from _mismatches(got[key], want[key], f"{where}.{key}")
    elif isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            yield f"{where}: {got!r} != {want!r}"
            return
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            yield from _mismatches(g, w, f"{where}[{i}]")
    elif isinstance(want, bool):
        if got is not want:
            yield f"{where}: {got!r} != {want!r}"
    elif isinstance(want, int):
        # 64-bit integers beyond 2^53 come as decimal strings (JSON numbers are doubles)
        if isinstance(got, bool) or not isinstance(got, int | str) or int(got) != want:
            yield f"{where}: {got!r} != {want!r}"
    elif isinstance(want, float):
        if isinstance(got, str):  # NaN / Infinity, written as strings by read_bag.mjs
            ok = got == str(want).replace("inf", "Infinity").replace("nan", "NaN")
        else:
            ok = isinstance(got, int | float) and not isinstance(got, bool)
            ok = ok and (math.isclose(got, want, rel_tol=TOL, abs_tol=TOL) or got == want)
        if not ok:
            yield f"{where}: {got!r} != {want!r}"
    elif got != want:
        yield f"{where}: {got!r} != {want!r}"


def _assert_agrees(
    result: dict[str, Any],
    python: dict[str, _Topic],
    to_plain: Callable[[Any], Any],
    *,
    all_messages: bool = False,
) -> None:
    """The Foxglove result names exactly the Python reader's topics, with the same schema,
    count and log times, nothing failed or had trailing bytes, and the first and last (or
    every) decoded message equal the Python decoding."""
    got = result["topics"]
    assert sorted(got) == sorted(python)
    for name, want in python.items():
        topic = got[name]
        assert topic["schema"] == want.schema, name
        assert (topic["schema_encoding"], topic["message_encoding"]) == ("ros2msg", "cdr")
        assert topic["message_count"] == want.count, name
        assert topic["decode_errors"] == 0, name
        assert topic["trailing_bytes_messages"] == 0, name  # schema text matches the payloads
        assert (topic["first_log_time"], topic["last_log_time"]) == (
            want.first_log_time,
            want.last_log_time,
        ), name
        assert want.decoder is not None
        expected = [to_plain(want.decoder(raw)) for raw in want.raw]
        decoded = topic["messages"] if all_messages else [topic["first_message"]]
        if not all_messages and want.count > 1:
            decoded.append(topic["last_message"])
        problems = list(_mismatches(decoded, expected, name))
        assert not problems, "\n".join(problems[:20])
    assert result["message_count"] == sum(t.count for t in python.values())


def test_there_are_sample_bags() -> None:
    """The parametrization below is not empty: the committed bags are found through git."""
    assert len(SAMPLE_MCAPS) >= 10
    assert not any(p.parent.name.startswith("demo_") for p in SAMPLE_MCAPS)


@pytest.mark.parametrize("mcap", SAMPLE_MCAPS, ids=[p.parent.name for p in SAMPLE_MCAPS])
def test_sample_bag_decodes_with_foxglove_libraries(
    mcap: Path,
    sample_results: dict[str, tuple[int, dict[str, Any], str]],
    to_plain: Callable[[Any], Any],
) -> None:
    """Every sample bag: read through its index (ros2 profile, zstd chunks, the rosbag2
    metadata record), every message decoded, and the same as the Python reader decodes."""
    code, result, stderr = sample_results[mcap.name]
    assert code == 0, stderr
    assert result["ok"] and result["errors"] == [], result["errors"]
    assert result["reader"] == "indexed"
    assert result["profile"] == "ros2"
    assert result["compression"] == ["zstd"]
    assert "rosbag2" in result["metadata"]
    assert result["statistics_message_count"] == result["message_count"]
    python = _python_view(mcap)
    _assert_agrees(result, python, to_plain)
    # the few fields read_bag.mjs prints by default, against the Python decoding
    for topic, path, pick in [
        ("/balance/estimate", "sfpe.point", lambda m: m["sfpe"]["point"]),
        ("/balance/estimate", "com", lambda m: m["com"]),
        ("/joint_states", "position", lambda m: m["position"]),
    ]:
        decoder = python[topic].decoder
        assert decoder is not None
        want = pick(to_plain(decoder(python[topic].raw[0])))
        shown = result["topics"][topic]["first"][path]
        if isinstance(want, dict):
            assert set(shown) == set(want) == {"x", "y", "z"}
            assert all(abs(shown[k] - want[k]) <= TOL for k in want), (topic, shown, want)
        else:
            assert len(shown) == len(want) == 14
            assert np.max(np.abs(np.subtract(shown, want))) <= TOL, (topic, shown, want)


@pytest.fixture
def fresh_bag(
    tmp_path: Path, rng: np.random.Generator, make_message: Callable[..., dict[str, Any]]
) -> Path:
    """A bag from the project's writer: 4 random messages (random strings, sequences, extreme
    integers) of every recorded type on its topic, plus the balance_msgs element types."""
    topics = {
        **TOPIC_TYPES,
        "/test/balance_point": "balance_msgs/msg/BalancePoint",
        "/test/foot_contact": "balance_msgs/msg/FootContact",
    }
    with BagWriter(tmp_path / "fresh") as bag:
        for i in range(4):
            for j, (topic, msgtype) in enumerate(sorted(topics.items())):
                bag.write(topic, msgtype, 1_000_000 * (i + 1) + j, make_message(msgtype, rng))
    return tmp_path / "fresh" / "fresh_0.mcap"


def test_fresh_bag_every_message_equals_python_decoding(
    fresh_bag: Path, read_bag: ReadBag, to_plain: Callable[[Any], Any]
) -> None:
    """Every message of every type the project records (BalanceEstimate, FootContacts,
    GaitTargets, ...) written by BagWriter decodes in Foxglove's libraries to exactly what
    mcap_ros2 decodes."""
    code, (result,), stderr = read_bag(fresh_bag, flag="--all-messages")
    assert code == 0, stderr
    assert result["ok"] and result["reader"] == "indexed", result["errors"]
    python = _python_view(fresh_bag, keep_all=True)
    assert python["/balance/estimate"].schema == "balance_msgs/msg/BalanceEstimate"
    assert len(python) == len(TOPIC_TYPES) + 2
    assert all(t.count == 4 for t in python.values())
    _assert_agrees(result, python, to_plain, all_messages=True)


def test_truncated_bag_fails_naming_the_file(tmp_path: Path, read_bag: ReadBag) -> None:
    """A bag cut in the middle: exit code 1, the error names the file and says it is
    truncated; the intact bag read in the same run is still fine."""
    source = min(SAMPLE_MCAPS, key=lambda p: p.stat().st_size)
    data = source.read_bytes()
    cut = tmp_path / "cut_0.mcap"
    cut.write_bytes(data[: len(data) // 2])
    code, results, stderr = read_bag(cut, source, flag=None)
    assert code == 1
    bad, good = results
    assert not bad["ok"] and bad["reader"] == "stream"
    assert good["ok"] and good["errors"] == []
    assert any("truncated" in e for e in bad["errors"]), bad["errors"]
    lines = [line for line in stderr.splitlines() if line.startswith(f"read_bag: {cut}: ")]
    assert lines, stderr
    assert any("no MCAP magic at the end of the file (truncated" in line for line in lines)
    assert not any(str(source) in line for line in stderr.splitlines())
    # what could be read before the cut was decoded, and is counted as such
    assert 0 < bad["message_count"] < good["message_count"]


def test_unindexed_copy_is_read_as_a_stream(
    tmp_path: Path, read_bag: ReadBag, to_plain: Callable[[Any], Any]
) -> None:
    """Foxglove reads an MCAP without chunk indexes through the stream reader; so does
    read_bag.mjs, and it still decodes every message of the copied sample bag."""
    source = min(SAMPLE_MCAPS, key=lambda p: p.stat().st_size)
    copy = tmp_path / "unindexed_0.mcap"
    with source.open("rb") as stream, copy.open("wb") as out:
        reader = make_reader(stream)
        writer = Writer(
            out,
            index_types=IndexType.NONE,
            repeat_channels=False,
            repeat_schemas=False,
            use_statistics=False,
            use_summary_offsets=False,
        )
        writer.start(profile="ros2", library="unindexed copy")
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema is not None
            if schema.id not in schema_ids:
                schema_ids[schema.id] = writer.register_schema(
                    schema.name, schema.encoding, schema.data
                )
            if channel.id not in channel_ids:
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schema_ids[schema.id],
                    dict(channel.metadata),
                )
            writer.add_message(
                channel_ids[channel.id],
                message.log_time,
                message.data,
                message.publish_time,
                message.sequence,
            )
        writer.finish()
    code, (result,), stderr = read_bag(copy)
    assert code == 0, stderr
    assert result["ok"] and result["reader"] == "stream", result["errors"]
    assert result["notes"] == [
        "indexed reader: File is not indexed [library=unindexed copy]: read as a stream"
    ]
    _assert_agrees(result, _python_view(source), to_plain)


def test_rclpy_serialized_padding_decodes_and_is_counted(tmp_path: Path, read_bag: ReadBag) -> None:
    """Bytes from rclpy's serialize_message (what a recorder subscribed to DDS stores) may end
    in padding after the message: Foxglove's reader decodes them (CDR ignores trailing bytes),
    read_bag.mjs counts them as trailing bytes, not as errors."""
    serialization = pytest.importorskip("rclpy.serialization")
    joint_state = pytest.importorskip("sensor_msgs.msg").JointState
    msg = joint_state()
    msg.name = ["left_knee"]
    msg.position = [0.25]
    raw = serialization.serialize_message(msg)
    exact = balance_typestore().serialize_cdr(
        build_message("sensor_msgs/msg/JointState", {"name": ["left_knee"], "position": [0.25]}),
        "sensor_msgs/msg/JointState",
    )
    assert len(raw) > len(exact)  # rclpy's padding (see test_dds_interop.py)
    with BagWriter(tmp_path / "padded") as bag:
        bag.write_raw("/joint_states", "sensor_msgs/msg/JointState", 1_000, raw)
    code, (result,), stderr = read_bag(tmp_path / "padded" / "padded_0.mcap")
    assert code == 0, stderr
    topic = result["topics"]["/joint_states"]
    assert topic["decode_errors"] == 0
    assert topic["first_message"]["name"] == ["left_knee"]
    assert topic["first_message"]["position"] == [0.25]
    assert topic["trailing_bytes_messages"] == 1
    assert topic["max_trailing_bytes"] == len(raw) - len(exact)

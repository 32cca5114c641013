"""Read rosbag2 MCAP bags (or bare ``.mcap`` files) tolerantly, for offline analysis.

Unlike a strict reader, :class:`BagReader` keeps what it can: a truncated or corrupted file
yields every message up to the damage, an unknown message type is decoded from the
definition the bag carries (or its topic is skipped), a message that fails to decode is
counted and skipped. Every such event is recorded in :attr:`BagReader.problems` as a
sentence naming the file and what was lost; only a bag with nothing readable raises.

The data section is parsed here rather than with ``mcap``'s StreamReader (several times
slower on long bags): chunks are decompressed and CRC-checked, the wanted messages are
located through the message indexes that follow each chunk (vectorized; validated against
the records, with a record-by-record walk as fallback), other index records are skipped.
CDR is deserialized with the project's typestore (rosbags).
"""

from __future__ import annotations

import contextlib
import struct
import zlib
from collections import Counter
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

import lz4.frame
import numpy as np
import yaml
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Schema
from numpy.typing import NDArray
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from balance_estimators.bags.errors import BagFormatError
from balance_estimators.bags.messages import deserialize
from balance_estimators.bags.typestore import balance_typestore, find_msg_dir, type_hash

__all__ = ["BagMessage", "BagReader", "BagTopic", "read_all", "resolve_bag_files"]


class BagMessage(NamedTuple):
    """One message read from a bag: topic, type, log time (ns) and the decoded message."""

    topic: str
    msgtype: str
    stamp_ns: int
    msg: Any


@dataclass(frozen=True)
class BagTopic:
    """A topic seen in a bag: its type and how many of its messages were read."""

    name: str
    msgtype: str
    count: int
    type_hash: str = ""
    """The channel's ``topic_type_hash`` (REP-2011 RIHS01), empty when the writer gave none."""
    foreign: bool = False
    """The bag's definition of ``msgtype`` differs from this project's (decoded with the bag's)."""


def resolve_bag_files(path: str | Path) -> tuple[list[Path], dict[str, Any] | None, list[str]]:
    """MCAP files of a bag, its ``metadata.yaml`` content (``None`` if absent or unreadable)
    and what was wrong with that file (a message each; the bag is read without it).

    ``path`` is a bag directory (files from ``metadata.yaml``'s ``relative_file_paths``,
    else every ``*.mcap`` in it) or a single ``.mcap`` file.

    Raises:
        BagFormatError: the path does not exist, or is a directory without MCAP files.
    """
    path = Path(path)
    if path.is_file():
        with path.open("rb") as stream:
            magic = stream.read(len(_MAGIC))
        if magic != _MAGIC and path.suffix != ".mcap":
            msg = f"{str(path)!r} is not a bag (expected a bag directory or an .mcap file)"
            raise BagFormatError(msg)
        return [path], None, []
    if not path.is_dir():
        msg = f"bag {str(path)!r} does not exist (expected a bag directory or an .mcap file)"
        raise BagFormatError(msg)
    meta: dict[str, Any] | None = None
    meta_path = path / "metadata.yaml"
    files: list[Path] = []
    problems: list[str] = []
    if meta_path.is_file():
        try:
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when present
            loaded = yaml.load(meta_path.read_text(encoding="utf-8"), Loader=loader)
            meta = loaded["rosbag2_bagfile_information"]
            if not isinstance(meta, dict):
                raise TypeError("rosbag2_bagfile_information is not a mapping")
            files = [path / Path(str(name)).name for name in meta["relative_file_paths"]]
        except (yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError, OSError) as err:
            meta = None
            detail = f"{type(err).__name__}: {err}".splitlines()[0]
            problems.append(
                f"{meta_path}: not a readable rosbag2 metadata file ({detail}); the bag is "
                "read without it (no custom_data, e.g. robot_model)"
            )
        else:
            custom = meta.get("custom_data")
            if custom is not None and not isinstance(custom, dict):
                problems.append(
                    f"{meta_path}: custom_data is a {type(custom).__name__}, expected a "
                    "mapping of strings; ignored"
                )
                meta = {k: v for k, v in meta.items() if k != "custom_data"}
    if not files:
        files = sorted(path.glob("*.mcap"))
    if not files:
        msg = f"bag directory {str(path)!r} holds no .mcap file"
        raise BagFormatError(msg)
    return files, meta, problems


class BagReader:
    """Stream the messages of one bag, recording (not raising) partial damage.

    Args:
        path: bag directory or ``.mcap`` file.
        validate_crcs: check chunk CRCs (a mismatch ends the file's readable part).

    Raises:
        BagFormatError: the path is not a bag (see :func:`resolve_bag_files`).
    """

    def __init__(self, path: str | Path, *, validate_crcs: bool = True) -> None:
        self.path = Path(path)
        self.files, self.metadata, problems = resolve_bag_files(self.path)
        self.validate_crcs = validate_crcs
        self.problems: list[str] = problems
        self._store = balance_typestore()
        self._private: Typestore | None = None
        self._counts: Counter[str] = Counter()
        self._types: dict[str, str] = {}
        self._hashes: dict[str, str] = {}
        self._foreign_topics: set[str] = set()
        self._foreign_stores: dict[str, Typestore | None] = {}
        self.progress: Callable[[int], None] | None = None
        """Called with the number of bytes read since the last call (for progress bars)."""

    @property
    def custom_data(self) -> dict[str, str]:
        """``custom_data`` of ``metadata.yaml`` (empty without one)."""
        data = (self.metadata or {}).get("custom_data") or {}
        return {str(k): str(v) for k, v in data.items()}

    @property
    def topics(self) -> dict[str, BagTopic]:
        """Topics seen so far by :meth:`messages`, with the counts actually read."""
        return {
            name: BagTopic(
                name,
                msgtype,
                self._counts[name],
                self._hashes.get(name, ""),
                name in self._foreign_topics,
            )
            for name, msgtype in self._types.items()
        }

    def _problem(self, text: str) -> None:
        if text not in self.problems:
            self.problems.append(text)

    def _foreign_store(self, schema: Schema | None, msgtype: str, where: str) -> Typestore | None:
        """A typestore with the bag's own definition of a type whose hash differs from ours."""
        if msgtype in self._foreign_stores:
            return self._foreign_stores[msgtype]
        store: Typestore | None = None
        if schema is not None and schema.encoding == "ros2msg" and schema.data:
            try:
                store = get_typestore(Stores.EMPTY)
                store.register(get_types_from_msg(schema.data.decode(), msgtype))
            except Exception as err:  # rosbags raises several parser/typesys error types
                self._problem(
                    f"{where}: the bag's definition of {msgtype!r} differs from this project's "
                    f"and does not parse ({type(err).__name__}: {err}); its messages are skipped"
                )
                store = None
            else:
                self._problem(
                    f"{where}: the bag's definition of {msgtype!r} differs from this project's "
                    "(type hash); decoded with the bag's definition"
                )
        else:
            self._problem(
                f"{where}: the bag's definition of {msgtype!r} differs from this project's "
                "(type hash) and the bag carries no ros2msg schema; its messages are skipped"
            )
        self._foreign_stores[msgtype] = store
        return store

    def _store_for(
        self, schema: Schema | None, msgtype: str, where: str, digest: str = ""
    ) -> Typestore | None:
        """The typestore that decodes ``msgtype``, registering the bag's definition if needed.

        A known type whose recorded ``topic_type_hash`` differs from this project's is decoded
        with the bag's own definition (a separate typestore), never with ours.
        """
        if msgtype in self._store.fielddefs:
            if digest and digest != type_hash(msgtype):
                return self._foreign_store(schema, msgtype, where)
            return self._store
        if self._private is not None and msgtype in self._private.fielddefs:
            return self._private
        if schema is None or schema.encoding != "ros2msg" or not schema.data:
            encoding = schema.encoding if schema is not None else "none"
            self._problem(
                f"{where}: unknown message type {msgtype!r} without a ros2msg definition "
                f"(schema encoding {encoding!r}); its messages are skipped"
            )
            return None
        if self._private is None:
            private = get_typestore(Stores.ROS2_JAZZY)
            msg_dir = find_msg_dir()
            for path in sorted(msg_dir.glob("*.msg")):
                name = f"balance_msgs/msg/{path.stem}"
                private.register(get_types_from_msg(path.read_text(encoding="utf-8"), name))
            self._private = private
        try:
            self._private.register(get_types_from_msg(schema.data.decode(), msgtype))
        except Exception as err:  # rosbags raises several parser/typesys error types
            self._problem(
                f"{where}: unknown message type {msgtype!r} and its definition in the bag "
                f"does not parse ({type(err).__name__}: {err}); its messages are skipped"
            )
            return None
        self._problem(
            f"{where}: message type {msgtype!r} is not in balance_msgs or ROS 2 Jazzy; "
            "decoded with the definition stored in the bag"
        )
        return self._private

    def messages(
        self, topics: Collection[str] | None = None, *, raw: bool = False
    ) -> Iterator[BagMessage]:
        """Yield the messages of every file in order (``raw``: CDR bytes, not decoded).

        Args:
            topics: only these topics (default: all).
            raw: yield the serialized bytes instead of decoded messages.

        Raises:
            BagFormatError: no file of the bag had a single readable record.
        """
        failed: Counter[str] = Counter()
        first_error: dict[str, str] = {}
        for batch in self._batches(topics):
            for (topic, msgtype, store), stamp, payload in batch:
                if raw:
                    yield BagMessage(topic, msgtype, stamp, payload)
                    continue
                try:
                    decoded = deserialize(store, payload, msgtype)
                except Exception as err:  # generated code raises assorted errors
                    failed[topic] += 1
                    first_error.setdefault(topic, f"{type(err).__name__}: {err}")
                    self._counts[topic] -= 1
                    continue
                yield BagMessage(topic, msgtype, stamp, decoded)
        for topic, count in failed.items():
            self._problem(
                f"{self.path} topic {topic!r}: {count} messages could not be decoded "
                f"(first: {first_error[topic]}); skipped"
            )

    def collect_raw(self, topics: Collection[str]) -> dict[str, tuple[list[int], list[bytes]]]:
        """Log times and CDR payloads of ``topics``, per topic (the fast path of analysis).

        Raises:
            BagFormatError: no file of the bag had a single readable record.
        """
        out: dict[str, tuple[list[int], list[bytes]]] = {t: ([], []) for t in topics}
        for batch in self._batches(topics, ordered=False):
            for (topic, _, _), stamp, payload in batch:
                stamps, payloads = out[topic]
                stamps.append(stamp)
                payloads.append(payload)
        return out

    def _batches(self, topics: Collection[str] | None, ordered: bool = True) -> Iterator[list[Any]]:
        """Batches of ``((topic, msgtype, store), log_time, payload)`` of every file."""
        wanted = set(topics) if topics is not None else None
        readable_files = 0
        for file in self.files:
            readable = False
            for batch in self._file_batches(file, wanted, ordered):
                readable = True
                yield batch
            readable_files += readable
        if readable_files == 0:
            msg = f"bag {str(self.path)!r}: nothing readable; " + "; ".join(self.problems)
            raise BagFormatError(msg)

    def _file_batches(
        self, file: Path, wanted: set[str] | None, ordered: bool = True
    ) -> Iterator[list[Any]]:
        """Message batches (one per chunk) of one MCAP file. Any batch, even an empty one,
        means the file is readable (a channel was read, or the file was read to its end)."""
        try:
            stream = file.open("rb")
        except OSError as err:
            self._problem(f"{file}: cannot open ({err}); skipped")
            return
        schemas: dict[int, Schema] = {}
        # channel id -> (topic, msgtype, store); store None: the topic is not yielded
        channels: dict[int, tuple[str, str, Typestore | None]] = {}
        counts = self._counts
        unknown = 0
        read = 0
        position = 0

        def add_channel(record: Channel) -> None:
            if record.id in channels:  # known from the summary (ids are unique per file)
                return
            schema = schemas.get(record.schema_id)
            msgtype = schema.name if schema is not None else ""
            where = f"{file} topic {record.topic!r}"
            store: Typestore | None
            if record.message_encoding != "cdr":
                self._problem(
                    f"{where}: message encoding {record.message_encoding!r} is not cdr; "
                    "its messages are skipped"
                )
                store = None
            else:
                digest = record.metadata.get("topic_type_hash", "")
                store = self._store_for(schema, msgtype, where, digest)
                if store is not None and store is not self._store and store is not self._private:
                    self._foreign_topics.add(record.topic)
                if digest:
                    self._hashes.setdefault(record.topic, digest)
            if wanted is not None and record.topic not in wanted:
                store = None
            channels[record.id] = (record.topic, msgtype, store)
            self._types.setdefault(record.topic, msgtype)

        summary = _summary_records(file)  # channels known before the first chunk
        for record in summary:
            if isinstance(record, Schema):
                schemas[record.id] = record
            else:
                add_channel(record)
        with contextlib.closing(stream):
            try:
                for record in _top_level_records(stream):
                    batch: list[Any] = []
                    if isinstance(record, IndexedChunk):
                        data = _chunk_data(record.chunk, self.validate_crcs)
                        fast = (
                            _indexed_messages(
                                data,
                                record.indexes,
                                channels,
                                ordered,
                                whole=not summary or not record.complete,
                            )
                            if record.indexes
                            else None
                        )
                        # the fast path still parses the chunk's schema and channel
                        # records (a topic added mid-recording whose first message lands
                        # in a later chunk), the slow one walks every record
                        batch, gaps = fast if fast is not None else ([], [(0, len(data))])
                        for pos, end in gaps:
                            while pos < end:
                                opcode, length = _RECORD_HEADER.unpack_from(data, pos)
                                body = pos + 9
                                pos = body + length
                                if pos > end:
                                    msg = f"record of {length} bytes overruns its chunk"
                                    raise BagFormatError(msg)
                                if opcode == Opcode.MESSAGE:
                                    channel = channels.get(_UINT16.unpack_from(data, body)[0])
                                    if channel is None:
                                        unknown += 1
                                    elif channel[2] is not None:
                                        stamp = _UINT64.unpack_from(data, body + 6)[0]
                                        batch.append((channel, stamp, data[body + 22 : pos]))
                                elif opcode == Opcode.SCHEMA:
                                    record_data = ReadDataStream(BytesIO(data[body:pos]))
                                    schema = Schema.read(record_data)
                                    schemas[schema.id] = schema
                                elif opcode == Opcode.CHANNEL:
                                    record_data = ReadDataStream(BytesIO(data[body:pos]))
                                    add_channel(Channel.read(record_data))
                    elif isinstance(record, Message):  # unchunked file
                        channel = channels.get(record.channel_id)
                        if channel is None:
                            unknown += 1
                        elif channel[2] is not None:
                            batch.append((channel, record.log_time, record.data))
                    elif isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        add_channel(record)
                    for (topic, _, _), _, _ in batch:
                        counts[topic] += 1
                    read += len(batch)
                    if self.progress is not None:
                        here = stream.tell()
                        self.progress(here - position)
                        position = here
                    yield batch
                yield []  # read to the end: readable, even if it holds no message
            except Exception as err:  # damaged input: mcap, zstd, struct, CRC errors
                kind = type(err).__name__
                detail = str(err) or "unexpected end of data"
                self._problem(
                    f"{file}: truncated or corrupted after {read} readable messages "
                    f"({kind}: {detail}); the rest of the file is skipped"
                )
        if unknown:
            self._problem(f"{file}: {unknown} messages on channels never defined; skipped")


_MAGIC = b"\x89MCAP0\r\n"
_CHUNK_HEADER = struct.Struct("<QQQI")
_SKIPPED = {
    Opcode.MESSAGE_INDEX,
    Opcode.CHUNK_INDEX,
    Opcode.ATTACHMENT,
    Opcode.ATTACHMENT_INDEX,
    Opcode.METADATA,
    Opcode.METADATA_INDEX,
    Opcode.STATISTICS,
    Opcode.SUMMARY_OFFSET,
    Opcode.HEADER,
}


def _read_exactly(stream: BinaryIO, size: int, what: str) -> bytes:
    data = stream.read(size)
    if len(data) != size:
        msg = f"file ends inside {what} ({len(data)} of {size} bytes)"
        raise BagFormatError(msg)
    return data


def _summary_records(file: Path) -> list[Schema | Channel]:
    """Schemas and channels from the summary section (empty when the file has none or is
    damaged: then they are read where they appear in the data section)."""
    try:
        with file.open("rb") as stream:
            summary = make_reader(stream).get_summary()
    except Exception:  # no footer, no summary, truncated: use the data section only
        return []
    if summary is None:
        return []
    return [*summary.schemas.values(), *summary.channels.values()]


def _top_level_records(stream: BinaryIO) -> Iterator[Any]:
    """The data section's records: chunks (as :class:`IndexedChunk`, with the message
    index records that follow them), schemas, channels, unchunked messages.

    Other index, statistics and metadata records are skipped without parsing (their per-entry
    parsing in ``mcap``'s StreamReader is slow for long bags); reading stops at DataEnd,
    before the summary section.

    Raises:
        BagFormatError: bad magic, or the file ends inside a record.
    """
    magic = stream.read(len(_MAGIC))
    if magic != _MAGIC:
        msg = f"not an MCAP file (magic {magic!r}, expected {_MAGIC!r})"
        raise BagFormatError(msg)
    unpack_header = _RECORD_HEADER.unpack
    while True:
        head = stream.read(9)
        if not head:
            msg = "file ends without a DataEnd record (truncated)"
            raise BagFormatError(msg)
        if len(head) != 9:
            msg = "file ends inside a record header (truncated)"
            raise BagFormatError(msg)
        opcode, length = unpack_header(head)
        if length > 2**31:
            msg = f"record of {length} bytes (opcode {opcode:#x}) is implausible (corrupted)"
            raise BagFormatError(msg)
        if opcode == Opcode.CHUNK:
            body = _read_exactly(stream, length, "a chunk")
            chunk = _parse_chunk(body)
            indexes: list[bytes] = []
            complete = True
            while True:  # the message index records that follow their chunk
                head = stream.read(9)
                if len(head) != 9:  # the file ends here: some indexes may be lost
                    stream.seek(-len(head), 1)
                    complete = False
                    break
                next_opcode, next_length = unpack_header(head)
                if next_opcode != Opcode.MESSAGE_INDEX or next_length > 2**31:
                    stream.seek(-9, 1)
                    break
                index = stream.read(next_length)
                if len(index) != next_length:  # truncated index: read the chunk the slow way
                    indexes = []
                    break
                indexes.append(index)
            yield IndexedChunk(chunk, indexes, complete)
            continue
        if opcode in _SKIPPED:
            stream.seek(length, 1)
        elif opcode == Opcode.DATA_END:
            return
        else:
            body = _read_exactly(stream, length, f"a record (opcode {opcode:#x})")
            reader = ReadDataStream(BytesIO(body))
            if opcode == Opcode.SCHEMA:
                yield Schema.read(reader)
            elif opcode == Opcode.CHANNEL:
                yield Channel.read(reader)
            elif opcode == Opcode.MESSAGE:
                yield Message.read(reader, length)
            # unknown opcodes are skipped, as the MCAP specification asks


class IndexedChunk(NamedTuple):
    """A chunk record and the bodies of the message index records that follow it
    (``complete``: another record followed them, so none can be missing)."""

    chunk: Chunk
    indexes: list[bytes]
    complete: bool = True


def _parse_chunk(body: bytes) -> Chunk:
    """A chunk record's fields (data still compressed)."""
    start, end, size, crc = _CHUNK_HEADER.unpack_from(body, 0)
    (name_len,) = struct.unpack_from("<I", body, 28)
    compression = body[32 : 32 + name_len].decode()
    pos = 32 + name_len
    (data_len,) = struct.unpack_from("<Q", body, pos)
    data = body[pos + 8 : pos + 8 + data_len]
    if len(data) != data_len:
        msg = "chunk data overruns its record (corrupted)"
        raise BagFormatError(msg)
    return Chunk(
        compression=compression,
        data=data,
        message_end_time=end,
        message_start_time=start,
        uncompressed_crc=crc,
        uncompressed_size=size,
    )


def _gather(arr: NDArray[np.uint8], offsets: NDArray[np.int64], size: int, dtype: str) -> Any:
    """Little-endian integers of ``size`` bytes at each offset of a byte array."""
    block = np.ascontiguousarray(arr[offsets[:, None] + np.arange(size)])
    return block.view(dtype)[:, 0]


def _indexed_messages(
    data: bytes,
    indexes: list[bytes],
    channels: dict[int, tuple[str, str, Typestore | None]],
    ordered: bool = True,
    whole: bool = True,
) -> tuple[list[Any], list[tuple[int, int]]] | None:
    """A chunk's wanted messages located through its message indexes, vectorized, and the
    byte ranges of the chunk no indexed message covers (its schema and channel records,
    which the caller parses; usually none).

    ``ordered``: keep file order across channels (per-channel order is always kept).
    ``whole``: also check that the indexes cover every message record and return the other
    ranges; without (a file whose summary listed the channels and whose indexes all came
    with the chunk, so nothing in between is needed) unwanted channels cost nothing and no
    ranges are returned.
    Returns None when the indexes cannot be trusted (an unknown channel, an offset that is
    not a message record of that channel, a length past the chunk, overlapping records, a
    message record no index lists, as when a truncated file lost some of a chunk's index
    records): the caller then walks the chunk record by record.
    """
    arr = np.frombuffer(data, dtype=np.uint8)
    end = len(data)
    found: list[tuple[NDArray[np.int64], tuple[str, str, Typestore | None], Any, Any, Any]] = []
    spans: list[tuple[NDArray[np.int64], NDArray[np.int64]]] = []
    for body in indexes:
        if len(body) < 6:
            return None
        (channel_id,) = _UINT16.unpack_from(body, 0)
        channel = channels.get(channel_id)
        if channel is None:
            return None
        if channel[2] is None and not whole:
            continue
        entries = np.frombuffer(body, dtype="<u8", offset=6).reshape(-1, 2)
        offsets = entries[:, 1].astype(np.int64)
        if offsets.size == 0:
            continue
        if offsets.min() < 0 or offsets.max() + 31 > end or np.any(arr[offsets] != Opcode.MESSAGE):
            return None
        lengths = _gather(arr, offsets + 1, 8, "<u8").astype(np.int64)
        stops = offsets + 9 + lengths
        if np.any(lengths < 22) or stops.max() > end:
            return None
        if np.any(_gather(arr, offsets + 9, 2, "<u2") != channel_id):
            return None
        spans.append((offsets, stops))
        if channel[2] is None:
            continue
        stamps = _gather(arr, offsets + 15, 8, "<u8")
        found.append((offsets, channel, stamps, offsets + 31, stops))
    gaps = _uncovered(data, spans) if whole else []
    if gaps is None:
        return None
    if len(found) == 1:
        offsets, channel, stamps, starts, stops = found[0]
        return [
            (channel, t, data[a:b])
            for t, a, b in zip(stamps.tolist(), starts.tolist(), stops.tolist(), strict=True)
        ], gaps
    rows = [
        (o, channel, t, data[a:b])
        for offsets, channel, stamps, starts, stops in found
        for o, t, a, b in zip(
            offsets.tolist(), stamps.tolist(), starts.tolist(), stops.tolist(), strict=True
        )
    ]
    if ordered:
        rows.sort(key=lambda r: r[0])  # file order across channels
    return [r[1:] for r in rows], gaps


def _uncovered(
    data: bytes, spans: list[tuple[NDArray[np.int64], NDArray[np.int64]]]
) -> list[tuple[int, int]] | None:
    """The byte ranges of a chunk's records outside the indexed message records `spans`
    ((offsets, stops) per channel): [(start, stop), ...], or None when they overlap or a
    range holds a message record (the indexes missed messages)."""
    end = len(data)
    if spans:
        starts = np.concatenate([a for a, _ in spans])
        stops = np.concatenate([b for _, b in spans])
        order = np.argsort(starts, kind="stable")
        starts, stops = starts[order], stops[order]
        if np.any(starts[1:] < stops[:-1]):
            return None
        edges = np.concatenate(([0], stops)), np.concatenate((starts, [end]))
        holes = np.flatnonzero(edges[1] > edges[0])
        gaps = [(int(edges[0][i]), int(edges[1][i])) for i in holes]
    else:
        gaps = [(0, end)] if end else []
    for pos, stop in gaps:
        while pos < stop:
            if pos + 9 > stop:
                return None
            opcode, length = _RECORD_HEADER.unpack_from(data, pos)
            if opcode == Opcode.MESSAGE:
                return None
            pos += 9 + length
        if pos != stop:
            return None
    return gaps


def _chunk_data(chunk: Chunk, validate_crc: bool) -> bytes:
    """A chunk's records, decompressed (zstd, lz4 or none) and CRC-checked.

    Raises:
        BagFormatError: unknown compression, wrong size or CRC mismatch.
    """
    if chunk.compression == "zstd":
        data = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
    elif chunk.compression == "lz4":
        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        msg = f"chunk compression {chunk.compression!r} is not supported (zstd, lz4 or none)"
        raise BagFormatError(msg)
    if len(data) != chunk.uncompressed_size:
        msg = f"chunk decompressed to {len(data)} bytes, expected {chunk.uncompressed_size}"
        raise BagFormatError(msg)
    if validate_crc and chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        msg = "chunk CRC mismatch (corrupted data)"
        raise BagFormatError(msg)
    return bytes(data)


_RECORD_HEADER = struct.Struct("<BQ")
_UINT16 = struct.Struct("<H")
_UINT64 = struct.Struct("<Q")


def read_all(path: str | Path) -> tuple[list[BagMessage], list[str]]:
    """All decoded messages of a bag and the problems met (convenience for tests/tools)."""
    reader = BagReader(path)
    messages = list(reader.messages())
    return messages, reader.problems

"""Decode many CDR messages of one type into numpy columns at once.

Robot-state streams repeat the same layout message after message: the same joint names,
the same frame ids, the same number of feet. Only the numbers change. So the byte offset of
every numeric field is found once, by walking one message's CDR layout
(:func:`cdr_layout`), and the payloads of a whole topic are stacked into a
``(messages, bytes)`` array from which each field is one strided view. Messages whose
non-numeric bytes differ from the first's (another joint order, a renamed frame) are
decoded one by one with the typestore instead, so the result never depends on the shortcut.

CDR (XCDR1, little endian; ``ros2`` ``cdr`` encoding): a 4-byte encapsulation header, then
fields in order, each primitive aligned to its size relative to the end of the header,
strings as ``uint32`` length (with NUL) + bytes, sequences as ``uint32`` count + elements.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.typesys.base import Nodetype
from rosbags.typesys.store import Typestore

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import deserialize

__all__ = ["Leaf", "cdr_layout", "cdr_layout_end", "decode_columns"]

_PRIMITIVES: dict[str, tuple[int, str]] = {
    "bool": (1, "u1"),
    "byte": (1, "u1"),
    "char": (1, "u1"),
    "int8": (1, "i1"),
    "uint8": (1, "u1"),
    "int16": (2, "<i2"),
    "uint16": (2, "<u2"),
    "int32": (4, "<i4"),
    "uint32": (4, "<u4"),
    "int64": (8, "<i8"),
    "uint64": (8, "<u8"),
    "float32": (4, "<f4"),
    "float64": (8, "<f8"),
}
_HEADER = 4
_UINT32 = struct.Struct("<I")


@dataclass(frozen=True)
class Leaf:
    """A numeric field (or numeric array) at a fixed byte offset of one message's CDR."""

    offset: int
    dtype: str
    count: int
    """Number of elements; 1 for a scalar."""
    scalar: bool


def _align(pos: int, size: int) -> int:
    rel = pos - _HEADER
    return pos + (-rel) % size


def cdr_layout(store: Typestore, msgtype: str, payload: bytes) -> dict[str, Leaf]:
    """Offsets of every numeric field of ``payload`` (a little-endian CDR ``msgtype``).

    See :func:`cdr_layout_end` for where the message ends.

    Paths are dotted field names with ``[i]`` for sequence/array elements of messages:
    ``"header.stamp.sec"``, ``"position"``, ``"feet[1].cop.x"``.

    Raises:
        BagError: the payload is not little-endian CDR or is shorter than its layout.
    """
    if len(payload) < _HEADER or payload[1] != 1:
        msg = f"{msgtype}: payload is not little-endian CDR (header {bytes(payload[:4])!r})"
        raise BagError(msg)
    leaves: dict[str, Leaf] = {}

    def read_u32(pos: int) -> tuple[int, int]:
        pos = _align(pos, 4)
        if pos + 4 > len(payload):
            msg = f"{msgtype}: payload of {len(payload)} bytes ends inside its layout"
            raise BagError(msg)
        return _UINT32.unpack_from(payload, pos)[0], pos + 4

    def walk_base(basetype: str, path: str, pos: int, count: int, scalar: bool) -> int:
        if basetype in ("string", "wstring"):
            for _ in range(count):
                length, pos = read_u32(pos)
                pos += length * (1 if basetype == "string" else 4)
            return pos
        size, dtype = _PRIMITIVES[basetype]
        if count == 0:
            return pos
        pos = _align(pos, size)
        leaves[path] = Leaf(pos, dtype, count, scalar)
        return pos + size * count

    def walk(name: str, prefix: str, pos: int) -> int:
        fields: list[tuple[str, Any]] = list(store.fielddefs[name][1])
        for field, (nodetype, detail) in fields:
            path = f"{prefix}{field}"
            if nodetype == Nodetype.BASE:
                pos = walk_base(detail[0], path, pos, 1, True)
            elif nodetype == Nodetype.NAME:
                pos = walk(detail, f"{path}.", pos)
            else:
                (elem_type, elem_detail), length = detail
                if nodetype == Nodetype.SEQUENCE:
                    length, pos = read_u32(pos)
                if elem_type == Nodetype.BASE:
                    pos = walk_base(elem_detail[0], path, pos, length, False)
                else:
                    for i in range(length):
                        pos = walk(elem_detail, f"{path}[{i}].", pos)
        if pos > len(payload):
            msg = f"{msgtype}: payload of {len(payload)} bytes ends inside its layout"
            raise BagError(msg)
        return pos

    leaves[_END] = Leaf(walk(msgtype, "", _HEADER), "u1", 0, True)
    return leaves


_END = "\x00end"
"""Pseudo-leaf of a layout: ``offset`` is the end of the message (trailing bytes follow)."""


def cdr_layout_end(layout: dict[str, Leaf]) -> int:
    """Bytes of the message proper; serializers may append padding after it."""
    return layout[_END].offset


def _column(rows: NDArray[np.uint8], leaf: Leaf) -> NDArray[Any]:
    size = np.dtype(leaf.dtype).itemsize
    block = np.ascontiguousarray(rows[:, leaf.offset : leaf.offset + size * leaf.count])
    values = block.view(leaf.dtype).reshape(rows.shape[0], leaf.count)
    return values[:, 0] if leaf.scalar else values


def _structural_ranges(layout: dict[str, Leaf], size: int) -> list[tuple[int, int]]:
    """Byte ranges of a layout that are not numeric fields (strings, lengths, padding)."""
    numeric = sorted(
        (leaf.offset, leaf.offset + np.dtype(leaf.dtype).itemsize * leaf.count)
        for leaf in layout.values()
    )
    ranges: list[tuple[int, int]] = []
    pos = 0
    for start, stop in numeric:
        if start > pos:
            ranges.append((pos, start))
        pos = max(pos, stop)
    if pos < size:
        ranges.append((pos, size))
    return ranges


def decode_columns(
    store: Typestore,
    msgtype: str,
    payloads: Sequence[bytes],
    paths: Sequence[str],
    fallback: Callable[[Any], dict[str, Any]] | None = None,
) -> dict[str, NDArray[Any]]:
    """Numeric fields ``paths`` of every payload, stacked: ``{path: (n,) or (n, count)}``.

    The first payload fixes the layout (its strings, sequence lengths). Payloads whose
    non-numeric bytes differ are decoded with the typestore and passed to ``fallback``,
    which must return ``{path: value}`` in the first payload's layout (e.g. reordering
    joints by name); without a ``fallback`` such payloads raise.

    Raises:
        BagError: a requested path is not a numeric field of the first payload, or a
            differing payload cannot be mapped.
    """
    n = len(payloads)
    if n == 0:
        return {}
    layout = cdr_layout(store, msgtype, payloads[0])
    if missing := [p for p in paths if p not in layout or p == _END]:
        msg = f"{msgtype}: no numeric field(s) {missing} in the recorded layout"
        raise BagError(msg)
    size = cdr_layout_end(layout)
    lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=n)
    same_size = lengths >= size  # trailing padding after the message is allowed
    rows = np.zeros((n, size), dtype=np.uint8)
    if (lengths == size).all():
        rows[:] = np.frombuffer(b"".join(payloads), dtype=np.uint8).reshape(n, size)
    else:
        index = np.flatnonzero(same_size)
        joined = b"".join(payloads[int(i)][:size] for i in index)
        rows[index] = np.frombuffer(joined, dtype=np.uint8).reshape(index.size, size)
    same = same_size.copy()
    for start, stop in _structural_ranges(layout, size):  # slices: no copies of rows
        same &= np.all(rows[:, start:stop] == rows[0, start:stop], axis=1)
    columns = {path: _column(rows, layout[path]) for path in paths}
    differing = np.flatnonzero(~same)
    if differing.size:
        if fallback is None:
            msg = (
                f"{msgtype}: {differing.size} of {n} messages differ in layout from the first "
                "(strings or sequence lengths) and no fallback mapping was given"
            )
            raise BagError(msg)
        columns = {path: np.array(col, copy=True) for path, col in columns.items()}
        for i in differing:
            values = fallback(deserialize(store, payloads[int(i)], msgtype))
            for path in paths:
                columns[path][i] = values[path]
    return columns

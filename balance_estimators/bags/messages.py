"""Build typestore messages from plain Python data, and turn them back into plain data.

Python callers (the simulation runner, tests) hand the recorder nested dicts, numpy arrays
and ints; ``build_message`` turns them into the typestore's message dataclasses, filling
every field the caller left out with its ROS default (0, ``False``, ``""``, empty sequence,
identity quaternion). Conveniences, documented so nothing is guessed silently:

* a ``builtin_interfaces/msg/Time`` (or ``Duration``) field accepts an ``int`` in
  nanoseconds;
* ``geometry_msgs/msg/Point``, ``Point32`` and ``Vector3`` accept a length-3 sequence
  ``(x, y, z)``; ``geometry_msgs/msg/Quaternion`` accepts ``(x, y, z, w)`` (ROS order).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from rosbags.typesys.base import Nodetype
from rosbags.typesys.store import Typestore

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.typestore import balance_typestore

__all__ = ["build_message", "deserialize", "message_to_dict", "ns_to_time", "time_to_ns"]

_NUMPY_DTYPES: dict[str, type[np.generic]] = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}

_XYZ_TYPES = {"geometry_msgs/msg/Point", "geometry_msgs/msg/Point32", "geometry_msgs/msg/Vector3"}
_TIME_TYPES = {"builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration"}
_QUATERNION = "geometry_msgs/msg/Quaternion"


def ns_to_time(stamp_ns: int) -> dict[str, int]:
    """Split a stamp in nanoseconds into ``{"sec", "nanosec"}`` (floor division, ns ≥ 0)."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def time_to_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/msg/Time`` message (``sec``·10⁹ + ``nanosec``)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _base_default(basetype: str) -> Any:
    if basetype in ("string", "wstring"):
        return ""
    if basetype == "bool":
        return False
    if basetype.startswith("float"):
        return 0.0
    return 0


def _convert_base(basetype: str, value: Any, where: str) -> Any:
    if basetype in ("string", "wstring"):
        if not isinstance(value, str):
            msg = f"{where}: expected a str, got {type(value).__name__} {value!r}"
            raise BagError(msg)
        return value
    if basetype == "bool":
        return bool(value)
    try:
        if basetype.startswith("float"):
            return float(value)
        return int(value)
    except (TypeError, ValueError):
        msg = f"{where}: expected a {basetype}, got {type(value).__name__} {value!r}"
        raise BagError(msg) from None


def _build_field(
    store: Typestore, desc: tuple[Any, Any], value: Any, where: str, *, present: bool
) -> Any:
    nodetype, detail = desc
    if nodetype == Nodetype.BASE:
        basetype = detail[0]
        return _convert_base(basetype, value, where) if present else _base_default(basetype)
    if nodetype == Nodetype.NAME:
        return _build(store, detail, value if present else None, where)
    # ARRAY (fixed length) or SEQUENCE (unbounded/bounded): detail = (element desc, length)
    (elem_type, elem_detail), length = detail
    fixed = nodetype == Nodetype.ARRAY
    if elem_type == Nodetype.BASE and elem_detail[0] in _NUMPY_DTYPES:
        dtype = _NUMPY_DTYPES[elem_detail[0]]
        if not present:
            return np.zeros(length if fixed else 0, dtype=dtype)
        arr = np.ascontiguousarray(value, dtype=dtype).reshape(-1)  # serializer needs it
        if fixed and arr.size != length:
            msg = f"{where}: expected {length} values, got {arr.size}"
            raise BagError(msg)
        return arr
    items: Sequence[Any] = [] if not present else list(value)
    if fixed and present and len(items) != length:
        msg = f"{where}: expected {length} items, got {len(items)}"
        raise BagError(msg)
    if not present and fixed:
        items = [None] * length
    elem_desc = (elem_type, elem_detail)
    return [
        _build_field(store, elem_desc, item, f"{where}[{i}]", present=item is not None)
        for i, item in enumerate(items)
    ]


def _build(store: Typestore, msgtype: str, data: Any, where: str) -> Any:
    cls = store.types.get(msgtype)
    if cls is None:
        msg = f"{where}: message type {msgtype!r} is not in the typestore"
        raise BagError(msg)
    if isinstance(data, cls):
        return data
    if data is None:
        data = {}
    elif hasattr(data, "get_fields_and_field_types"):  # a ROS (rclpy) message object
        data = _ros_fields(data)
    if msgtype in _TIME_TYPES and isinstance(data, (int, np.integer)):
        data = ns_to_time(int(data))
    elif msgtype in _XYZ_TYPES and not isinstance(data, Mapping) and len(data) == 3:
        data = dict(zip("xyz", data, strict=True))
    elif msgtype == _QUATERNION and not isinstance(data, Mapping) and len(data) == 4:
        data = dict(zip("xyzw", data, strict=True))
    if not isinstance(data, Mapping):
        msg = f"{where}: expected a mapping (or {cls.__name__}) for {msgtype}, got {data!r}"
        raise BagError(msg)
    fields = store.fielddefs[msgtype][1]
    names = [name for name, _ in fields]
    if unknown := sorted(set(data) - set(names)):
        msg = f"{where}: {msgtype} has no field(s) {unknown}; its fields are {names}"
        raise BagError(msg)
    kwargs = {}
    for name, desc in fields:
        present = name in data
        if not present and msgtype == _QUATERNION and name == "w":
            kwargs[name] = 1.0
            continue
        kwargs[name] = _build_field(store, desc, data.get(name), f"{where}.{name}", present=present)
    return cls(**kwargs)


def _ros_fields(msg: Any) -> dict[str, Any]:
    """Field mapping of an rclpy message object (duck-typed: no rclpy import here)."""

    def value(v: Any) -> Any:
        if hasattr(v, "get_fields_and_field_types"):
            return _ros_fields(v)
        if isinstance(v, (list, tuple)) and v and hasattr(v[0], "get_fields_and_field_types"):
            return [_ros_fields(x) for x in v]
        if isinstance(v, (bytes, bytearray)):
            return list(v)
        return v

    return {name: value(getattr(msg, name)) for name in msg.get_fields_and_field_types()}


def build_message(msgtype: str, data: Any, store: Typestore | None = None) -> Any:
    """Build a message of ``msgtype`` from a nested mapping (or return it if already one).

    Args:
        msgtype: full type name, e.g. ``"balance_msgs/msg/FootContacts"``.
        data: a message instance of that type, a ROS (rclpy) message object of that type,
            or a mapping of field name → value (nested mappings for message fields,
            sequences / numpy arrays for arrays). Missing fields take their ROS defaults.
        store: typestore; default :func:`balance_typestore`.

    Raises:
        BagError: unknown type, unknown field or a value of the wrong kind (the message
            names the field path and what was expected).
    """
    return _build(store or balance_typestore(), msgtype, data, msgtype)


def message_to_dict(msg: Any) -> Any:
    """Plain-Python copy of a typestore message: dicts, lists and scalars (for JSON, tests)."""
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [message_to_dict(item) for item in msg]
    if isinstance(msg, np.generic):
        return msg.item()
    msgtype = getattr(msg, "__msgtype__", None)
    if msgtype is None:
        return msg
    # The field list comes from the typestore: constants are class attributes, not fields.
    fields = balance_typestore().fielddefs[msgtype][1]
    return {name: message_to_dict(getattr(msg, name)) for name, _ in fields}


def deserialize(store: Typestore, raw: bytes | memoryview, msgtype: str) -> Any:
    """Decode CDR like ``store.deserialize_cdr``, but accept trailing bytes after the message.

    rosbags refuses more than 3 bytes after a message; serializers that round the buffer up
    (``rclpy.serialization.serialize_message`` adds up to 8 bytes to a JointState with empty
    arrays) are valid CDR all the same, so those bytes are ignored here.

    Raises:
        BagError: not CDR, or the message does not fit its type.
    """
    try:
        return store.deserialize_cdr(raw, msgtype)
    except Exception as err:  # SerdeError (size), struct/Unicode errors (truncated data)
        first = err
    data = memoryview(raw)
    if len(data) < 4 or bytes(data[:2]) not in (b"\x00\x00", b"\x00\x01"):
        msg = f"{msgtype}: not a CDR payload ({first})"
        raise BagError(msg) from None
    msgdef = store.get_msgdef(msgtype)
    func = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    try:
        message, _ = func(data[4:], 0, msgdef.cls, store)
    except Exception:  # the payload really is malformed
        msg = f"{msgtype}: {first}"
        raise BagError(msg) from None
    return message

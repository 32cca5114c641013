"""rclpy messages from the plain mappings of :mod:`balance_estimators.bags.convert`.

The bag tools and the nodes share one converter per message (suite result → mapping); this
module only turns such a mapping into an rclpy message instance, recursively, using each
message class's own field table (``get_fields_and_field_types``).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from functools import cache
from typing import Any

__all__ = ["message_class", "to_ros"]


@cache
def message_class(type_name: str) -> Any:
    """The rclpy class of ``pkg/Name`` or ``pkg/msg/Name`` (e.g. ``geometry_msgs/Point``)."""
    parts = type_name.split("/")
    pkg, name = parts[0], parts[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


@cache
def _fields(cls: type) -> tuple[tuple[str, Any, bool], ...]:
    """(field, nested message class or None, is_sequence) for every field of ``cls``."""
    out = []
    for field, typ in cls.get_fields_and_field_types().items():  # type: ignore[attr-defined]
        seq = typ.startswith("sequence<") or typ.endswith("]")
        base = typ[len("sequence<") : -1].split(",")[0] if typ.startswith("sequence<") else typ
        base = base.split("[")[0]
        out.append((field, message_class(base) if "/" in base else None, seq))
    return tuple(out)


def to_ros(cls_or_name: type | str, data: Mapping[str, Any]) -> Any:
    """Build an rclpy message of ``cls_or_name`` from a nested mapping (missing fields: defaults)."""
    cls = message_class(cls_or_name) if isinstance(cls_or_name, str) else cls_or_name
    msg = cls()
    _fill(msg, cls, data)
    return msg


def _fill(msg: Any, cls: type, data: Mapping[str, Any]) -> None:
    """Set the fields of ``msg`` (a ``cls``) from ``data``; a nested message field is filled in
    place (its default instance already exists: building a second one and assigning it through
    the type-checking property costs twice as much)."""
    for field, nested, seq in _fields(cls):
        if field not in data:
            continue
        value = data[field]
        if nested is None:
            setattr(
                msg, field, list(value) if seq and not isinstance(value, str | bytes) else value
            )
        elif seq:
            setattr(msg, field, [to_ros(nested, v) for v in value])
        else:
            _fill(getattr(msg, field), nested, value)

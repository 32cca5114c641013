"""The message typestore used for every bag: ROS 2 Jazzy's standard messages + balance_msgs.

``balance_msgs`` is defined as text in ``msg_schemas/msg/*.msg``; those files are parsed by
rosbags (``get_types_from_msg``) and registered into a Jazzy typestore, so bags can be
written and read without a built ``balance_msgs`` or rclpy.
"""

from __future__ import annotations

import json
import os
import re
import sys
from functools import cache, lru_cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from balance_estimators.bags.errors import BagError

__all__ = [
    "BALANCE_MSGS_PACKAGE",
    "balance_typestore",
    "find_msg_dir",
    "message_definition",
    "type_hash",
]

BALANCE_MSGS_PACKAGE = "balance_msgs"


def find_msg_dir() -> Path:
    """Directory holding ``balance_msgs``' ``.msg`` files.

    Looked up, in order: ``$BALANCE_MSGS_DIR``; the source tree (``msg_schemas/msg`` next
    to this package); ``share/balance_msgs/msg`` under each ``$AMENT_PREFIX_PATH`` entry.

    Raises:
        BagError: no candidate directory holds ``.msg`` files.
    """
    candidates: list[Path] = []
    if env := os.environ.get("BALANCE_MSGS_DIR"):
        candidates.append(Path(env))
    candidates.append(Path(__file__).resolve().parents[2] / "msg_schemas" / "msg")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / BALANCE_MSGS_PACKAGE / "msg")
    for candidate in candidates:
        if candidate.is_dir() and any(candidate.glob("*.msg")):
            return candidate
    msg = (
        f"no {BALANCE_MSGS_PACKAGE} .msg files found; looked in "
        f"{[str(c) for c in candidates]} (set BALANCE_MSGS_DIR to the msg directory)"
    )
    raise BagError(msg)


@lru_cache(maxsize=1)
def balance_typestore() -> Typestore:
    """A Jazzy typestore with every ``balance_msgs/msg/*`` type registered (cached).

    Returns:
        The shared typestore; do not register conflicting definitions into it.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = find_msg_dir()
    types = {}
    for path in sorted(msg_dir.glob("*.msg")):
        name = f"{BALANCE_MSGS_PACKAGE}/msg/{path.stem}"
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"), name))
    store.register(types)
    return store


# rosbag2_storage_mcap's dependency scan of a .msg text (field types, ignoring comments).
_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    {
        *("bool", "byte", "char", "float32", "float64", "string", "wstring"),
        *("int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"),
    }
)
_DELIMITER = "=" * 80 + "\n"


def _msgtype(name: str, package: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` (or bare ``Type`` in ``package``) → ``pkg/msg/Type``."""
    parts = name.split("/")
    if len(parts) == 1:
        return f"{package}/msg/{parts[0]}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


def _installed_msg(msgtype: str) -> str | None:
    """The installed ``share/<pkg>/msg/<Type>.msg`` of a standard type, when its rosidl type
    description (``<Type>.json``) has the same RIHS01 hash as the typestore's definition."""
    package, _, name = msgtype.split("/")
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in [*prefixes, sys.prefix]:
        base = Path(prefix) / "share" / package / "msg"
        msg_file, json_file = base / f"{name}.msg", base / f"{name}.json"
        if not (msg_file.is_file() and json_file.is_file()):
            continue
        try:
            hashes = json.loads(json_file.read_text(encoding="utf-8"))["type_hashes"]
            installed = next(h["hash_string"] for h in hashes if h["type_name"] == msgtype)
        except (OSError, ValueError, KeyError, StopIteration):
            continue
        if installed == balance_typestore().hash_rihs01(msgtype):
            return msg_file.read_text(encoding="utf-8")
    return None


def _own_text(msgtype: str) -> str:
    """One type's own .msg text, as rosbag2 would find it: the repository's file for
    balance_msgs; the installed .msg file for a standard type (if present and identical in
    hash); else rosbags' rendering of its Jazzy definition (same fields, no comments)."""
    package, _, name = msgtype.split("/")
    if package == BALANCE_MSGS_PACKAGE:
        return (find_msg_dir() / f"{name}.msg").read_text(encoding="utf-8")
    installed = _installed_msg(msgtype)
    if installed is not None:
        return installed
    text, _ = balance_typestore().gendefhash(msgtype, {}, ros_version=2)
    return text


@cache
def message_definition(msgtype: str) -> str:
    """The full ``ros2msg`` schema text of ``msgtype``, concatenated as rosbag2 writes it.

    Like rosbag2_storage_mcap's ``MessageDefinitionCache::get_full_text``: the root type's
    .msg text, then for each dependency (depth first, sorted, each once) a line of 80 ``=``,
    ``MSG: pkg/Type`` and that type's text. balance_msgs types use the repository's .msg
    files verbatim (comments and constants included); standard types use rosbags' Jazzy
    definitions.

    Raises:
        BagError: ``msgtype`` (or a dependency) is not in the typestore.
    """
    store = balance_typestore()
    seen: set[str] = set()

    def append(name: str) -> str:
        if name not in store.fielddefs:
            msg = f"message type {name!r} is not in the typestore; cannot write its definition"
            raise BagError(msg)
        text = _own_text(name)
        package = name.split("/")[0]
        deps = sorted(
            {
                found if "/" in found else f"{package}/{found}"
                for found in _FIELD_TYPE_RE.findall(text)
                if found not in _PRIMITIVES
            }
        )
        for dep in deps:
            if dep in seen:
                continue
            seen.add(dep)
            text += f"\n{_DELIMITER}MSG: {dep}\n" + append(_msgtype(dep, package))
        return text

    return append(msgtype)


@cache
def type_hash(msgtype: str) -> str:
    """REP-2011 type description hash (``RIHS01_…``) of ``msgtype``."""
    store = balance_typestore()
    if msgtype not in store.fielddefs:
        msg = f"message type {msgtype!r} is not in the typestore"
        raise BagError(msg)
    return store.hash_rihs01(msgtype)

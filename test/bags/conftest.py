"""Fixtures for the bag tests: seeded randomness, random messages of any type, plain views."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from rosbags.typesys.base import Nodetype

from balance_estimators.bags.typestore import balance_typestore

_INT_RANGES = {
    "byte": (0, 255),
    "char": (0, 255),
    "int8": (-128, 127),
    "uint8": (0, 255),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**62), 2**62),
    "uint64": (0, 2**63),
}


def _random_base(basetype: str, rng: np.random.Generator) -> Any:
    if basetype == "string":
        letters = "abcdefghijklmnopqrstuvwxyz_/ äö"
        return "".join(rng.choice(list(letters), size=int(rng.integers(0, 12))))
    if basetype == "bool":
        return bool(rng.integers(0, 2))
    if basetype == "float32":
        return float(np.float32(rng.normal(0.0, 10.0)))
    if basetype == "float64":
        return float(rng.normal(0.0, 10.0))
    low, high = _INT_RANGES[basetype]
    return int(rng.integers(low, high, endpoint=True))


def _random_field(desc: tuple[Any, Any], rng: np.random.Generator) -> Any:
    nodetype, detail = desc
    if nodetype == Nodetype.BASE:
        return _random_base(detail[0], rng)
    if nodetype == Nodetype.NAME:
        return random_message(detail, rng)
    elem, length = detail
    count = length if nodetype == Nodetype.ARRAY else int(rng.integers(0, 4))
    return [_random_field(elem, rng) for _ in range(count)]


def random_message(msgtype: str, rng: np.random.Generator) -> dict[str, Any]:
    """A plain-dict message of ``msgtype`` with every field set to a random, exact value.

    Floats of float32 fields are float32-representable, so round trips compare exactly.
    """
    store = balance_typestore()
    return {name: _random_field(desc, rng) for name, desc in store.fielddefs[msgtype][1]}


def plain(value: Any) -> Any:
    """Plain-data view of a decoded message from either reader (rosbags or mcap_ros2)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    if (msgtype := getattr(value, "__msgtype__", None)) is not None:  # rosbags message
        fields = balance_typestore().fielddefs[msgtype][1]
        return {name: plain(getattr(value, name)) for name, _ in fields}
    slots = getattr(type(value), "__slots__", None)
    if slots:  # mcap_ros2 lists constants (upper case, never a field name) among slots
        return {name: plain(getattr(value, name)) for name in slots if not name.isupper()}
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    return value


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator (reproducible random messages)."""
    return np.random.default_rng(20261213)


@pytest.fixture
def make_message() -> Callable[[str, np.random.Generator], dict[str, Any]]:
    """:func:`random_message`, as a fixture (test modules cannot import conftest)."""
    return random_message


@pytest.fixture
def to_plain() -> Callable[[Any], Any]:
    """:func:`plain`, as a fixture."""
    return plain

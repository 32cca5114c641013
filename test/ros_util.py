"""Helpers for tests that use real DDS: fill messages, wait for conditions, run peer processes."""

from __future__ import annotations

import random
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

_SCALARS: dict[str, Callable[[random.Random], Any]] = {
    "boolean": lambda r: r.random() < 0.5,
    "double": lambda r: r.uniform(-1e3, 1e3),
    "float": lambda r: float(int(r.uniform(-1e3, 1e3))),  # exactly representable in float32
    "string": lambda r: "".join(r.choice("abcxyz_019") for _ in range(r.randint(1, 12))),
    "uint8": lambda r: r.randint(0, 255),
    "octet": lambda r: bytes([r.randint(0, 255)]),
    "int8": lambda r: r.randint(-128, 127),
    "int32": lambda r: r.randint(-(2**31), 2**31 - 1),
    "uint32": lambda r: r.randint(0, 2**32 - 1),
    "int64": lambda r: r.randint(-(2**62), 2**62),
    "uint64": lambda r: r.randint(0, 2**63),
    "uint16": lambda r: r.randint(0, 65535),
    "int16": lambda r: r.randint(-32768, 32767),
}


def fill(msg: Any, rng: random.Random) -> Any:
    """Set every field of a rosidl message (recursively) to a random, non-default value."""
    import importlib

    for field, typ in msg.get_fields_and_field_types().items():
        seq = typ.startswith("sequence<")
        base = typ[len("sequence<") : -1] if seq else typ
        base = base.split(",")[0]
        if "[" in base:  # fixed-size array, e.g. double[9]
            base, n = base[:-1].split("[")
            setattr(msg, field, [_SCALARS[base](rng) for _ in range(int(n))])
            continue
        if base.startswith("string<"):
            base = "string"
        if base in _SCALARS:
            value: Any = (
                [_SCALARS[base](rng) for _ in range(rng.randint(1, 4))]
                if seq
                else _SCALARS[base](rng)
            )
        else:
            pkg, name = base.split("/")
            cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
            value = (
                [fill(cls(), rng) for _ in range(rng.randint(1, 3))] if seq else fill(cls(), rng)
            )
        setattr(msg, field, value)
    return msg


def wait_for(
    predicate: Callable[[], bool], spin: Callable[[], None], timeout: float = 10.0
) -> bool:
    """Spin until ``predicate()`` holds or ``timeout`` seconds pass; return whether it held."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        spin()
    return predicate()


@contextmanager
def peer_process(
    script: str | Path, *args: str, ready: str = "ready", timeout: float = 20.0
) -> Iterator[subprocess.Popen[str]]:
    """Start ``python script args``, wait for the ``ready`` line, stop it with SIGINT afterwards."""
    proc = subprocess.Popen(
        [sys.executable, str(script), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=ROOT,
    )
    try:
        deadline = time.monotonic() + timeout
        assert proc.stdout is not None
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                raise RuntimeError(f"{script} exited before it was ready (rc={proc.poll()})")
            if ready in line:
                break
        else:
            raise RuntimeError(f"{script} was not ready within {timeout} s")
        yield proc
    finally:
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

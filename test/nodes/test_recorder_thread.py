"""bag_recorder's writer thread (no ROS needed): a bag that refuses a message skips it; a
disk that fails stops the recording, keeps what was written and counts what came after."""

from __future__ import annotations

import errno
import time
from pathlib import Path
from typing import Any

import pytest

from balance_estimators.bags import BagReader, BagRecorder, build_message
from balance_estimators.bags.typestore import balance_typestore
from balance_estimators.nodes.recorder_node import _BagThread

CLOCK = "rosgraph_msgs/msg/Clock"


def _cdr(stamp: int) -> bytes:
    store = balance_typestore()
    return bytes(store.serialize_cdr(build_message(CLOCK, {"clock": stamp}), CLOCK))


def test_a_failing_disk_stops_the_recording_and_keeps_what_was_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    recorder = BagRecorder(tmp_path / "bag")
    real = recorder._writer.write_raw
    calls = {"n": 0}

    def disk_full_on_the_third(*args: Any) -> None:
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(*args)

    monkeypatch.setattr(recorder._writer, "write_raw", disk_full_on_the_third)
    thread = _BagThread(recorder)
    thread.start()
    for k in range(10):
        thread.write("/clock", CLOCK, k, _cdr(k))
    deadline = time.monotonic() + 10.0
    while not (tmp_path / "bag" / "metadata.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    # closed when it stopped, not only at finish(): a node killed now keeps a whole bag
    assert (tmp_path / "bag" / "metadata.yaml").exists() and thread.failed is not None
    thread.finish()
    assert not thread.is_alive()
    assert thread.written["/clock"] == 2 and thread.dropped == 8
    assert thread.failed is not None and "No space left" in thread.failed
    errors = thread.take_errors()
    assert any(e.startswith("recording stopped: OSError") for e in errors)
    assert thread.take_errors() == []
    thread.write("/clock", CLOCK, 11, _cdr(11))  # after the stop: counted, not queued
    assert thread.dropped == 9 and thread.queue.qsize() == 0
    reader = BagReader(tmp_path / "bag")  # closed: metadata.yaml written, two messages
    assert [m.stamp_ns for m in reader.messages(raw=True)] == [0, 1]
    assert reader.metadata is not None and reader.problems == []


def test_a_message_the_bag_refuses_is_skipped_and_the_recording_goes_on(tmp_path: Path) -> None:
    thread = _BagThread(BagRecorder(tmp_path / "bag"))
    thread.start()
    thread.write("/clock", CLOCK, 0, _cdr(0))
    thread.write("/clock", "no_such_pkg/msg/Nothing", 1, b"\x00\x01")  # BagError: unknown type
    thread.write("/clock", CLOCK, 2, _cdr(2))
    thread.finish()
    assert thread.failed is None and thread.written["/clock"] == 2 and thread.dropped == 0
    assert len(thread.take_errors()) == 1

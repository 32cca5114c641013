"""Helpers shared by the benchmarks (not a benchmark itself: ``make bench`` runs ``bench_*.py``).

* ``positive_int`` / ``positive_float``: argparse types refusing 0 and negatives with a usage
  error instead of a ZeroDivisionError or StatisticsError later (the package's
  :mod:`balance_estimators.cli_types`, re-exported);
* ``ros_domain``: a ROS domain of this process's own on localhost, by the test suite's lock
  scheme (test/conftest.py), held until the process exits;
* ``Drain``: reads a child process's stdout to the end in a daemon thread, so a chatty child
  never blocks on a full pipe once the benchmark has seen the line it was waiting for.

The benchmarks load this module with ``importlib.import_module("_common")`` (their own
directory is first on ``sys.path`` when run as scripts) rather than an ``import`` statement:
the package's import check (test/package/test_package.py) treats every imported top-level name
that is not first-party as a third-party dependency to declare.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO

from balance_estimators.cli_types import positive_float, positive_int

__all__ = ["Drain", "positive_float", "positive_int", "ros_domain"]


_HELD: list[IO[str]] = []
"""Lock files of the domain this process holds (kept open, hence locked, until exit)."""


def ros_domain() -> str:
    """Set ``ROS_DOMAIN_ID`` (unless already set) to the first id in 10..100 whose lock file
    no one holds — the test suite's scheme (test/conftest.py), so benchmarks and test runs on
    the same machine never share a domain — held until this process exits; discovery is kept
    on localhost. Children started afterwards inherit the domain. Returns the domain id."""
    if "ROS_DOMAIN_ID" not in os.environ:
        lock_dir = Path(os.environ.get("TMPDIR", "/tmp"))
        for domain in range(10, 101):
            f = open(lock_dir / f"balance_estimation_ros_domain_{domain}.lock", "w")  # noqa: SIM115
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            _HELD.append(f)
            os.environ["ROS_DOMAIN_ID"] = str(domain)
            break
        else:
            raise RuntimeError("no free ROS domain id in 10..100 on this machine")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return os.environ["ROS_DOMAIN_ID"]


class Drain:
    """Read ``proc.stdout`` (text mode) to its end in a daemon thread, keeping the lines."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        if proc.stdout is None:
            raise ValueError("the process was not started with stdout=PIPE")
        self.proc = proc
        self.lines: list[str] = []
        self._done = False
        self._cond = threading.Condition()
        self._thread = threading.Thread(target=self._read, args=(proc.stdout,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[str]) -> None:
        try:
            for line in stream:
                with self._cond:
                    self.lines.append(line)
                    self._cond.notify_all()
        finally:
            with self._cond:
                self._done = True
                self._cond.notify_all()

    def wait_for(self, marker: str, timeout: float) -> str:
        """The first line containing ``marker``; RuntimeError if the stream ends first or
        ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        i = 0
        with self._cond:
            while True:
                for line in self.lines[i:]:
                    if marker in line:
                        return line
                i = len(self.lines)
                if self._done:
                    try:
                        rc: int | None = self.proc.wait(timeout=2)
                    except subprocess.TimeoutExpired:
                        rc = None
                    raise RuntimeError(f"process exited before printing {marker!r} (rc={rc})")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RuntimeError(f"no {marker!r} within {timeout} s")
                self._cond.wait(left)

    def text(self, timeout: float = 10.0) -> str:
        """Everything read so far, after waiting up to ``timeout`` s for the end of the stream
        (call it once the process has exited)."""
        self._thread.join(timeout)
        with self._cond:
            return "".join(self.lines)

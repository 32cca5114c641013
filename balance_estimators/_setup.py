"""The set-up check shared by every node and command-line tool.

Run by a Python without the project's set-up (no venv, or a venv without the pinned wheels),
a node or CLI prints how to set up instead of a stack trace; imported as a library in such a
Python, the same text comes as an ImportError.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

__all__ = ["SETUP_HINT", "require_setup"]

SETUP_HINT = (
    "balance_estimation is not set up in this Python ({python}): {error}.\n"
    "Set it up with `make venv` (or `make test` / `make demo`, which do it first) in the\n"
    "repository, then run `.venv/bin/{exe}` (ROS nodes also as `ros2 run balance_estimation <node>`)."
)
LIBRARIES = ("numpy", "scipy", "yaml", "pinocchio", "numba")
_PACKAGE_DIR = Path(__file__).resolve().parent


def _running_as_tool() -> bool:
    """Whether the main program is one of this package's modules or console scripts."""
    argv = list(getattr(sys, "orig_argv", sys.argv))
    if "-m" in argv[:-1] and argv[argv.index("-m") + 1].startswith(
        ("balance_estimators", "sim_bridge")
    ):
        return True
    if not sys.argv or not sys.argv[0] or sys.argv[0] == "-m":
        return False
    main = Path(sys.argv[0]).resolve()
    return (
        _PACKAGE_DIR in main.parents
        or main.parent.name == "balance_estimation"
        or main.name.startswith("balance-")
    )


def require_setup(exe: str, modules: tuple[str, ...] = LIBRARIES) -> None:
    """Exit 2 with :data:`SETUP_HINT` (tool) or raise ImportError (library) if ``modules`` are missing."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if not missing:
        return
    text = SETUP_HINT.format(python=sys.executable, error=f"missing {', '.join(missing)}", exe=exe)
    if _running_as_tool():
        print(text, file=sys.stderr)
        raise SystemExit(2)
    raise ImportError(text)

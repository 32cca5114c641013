"""Point the ROS 2 wheels' exported CMake targets at this venv's Python and numpy headers.

The ros-jazzy-* wheels are built in a manylinux container whose Python lives in
/opt/python/cp311-cp311; their exported targets (``*Export.cmake``) keep that path in
INTERFACE_INCLUDE_DIRECTORIES, and CMake refuses to generate a build that uses them
("includes non-existent path"). This rewrites those paths, in place and idempotently,
to the headers of the interpreter running this script.

Usage: python tools/fix_ros_wheels.py VENV_PREFIX
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

WHEEL_PYTHON = "/opt/python/cp311-cp311"


def replacements() -> dict[str, str]:
    """Map each wheel-builder path to the matching path of this interpreter."""
    import numpy

    return {
        f"{WHEEL_PYTHON}/include/python3.11": sysconfig.get_paths()["include"],
        f"{WHEEL_PYTHON}/lib/python3.11/site-packages/numpy/_core/include": numpy.get_include(),
    }


def fix(prefix: Path) -> int:
    """Rewrite every CMake file under ``prefix/share``; return the number of files changed."""
    table = replacements()
    changed = 0
    for path in (prefix / "share").rglob("*.cmake"):
        text = path.read_text()
        if WHEEL_PYTHON not in text:
            continue
        new = text
        for old, repl in table.items():
            new = new.replace(old, repl)
        if new != text:
            path.write_text(new)
            changed += 1
        if WHEEL_PYTHON in new:
            print(f"[setup] warning: {path} still names {WHEEL_PYTHON}", file=sys.stderr)
    return changed


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    n = fix(Path(sys.argv[1]))
    print(f"[setup] fixed the Python include paths of {n} ROS wheel CMake export files")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Test-session environment: ROS 2 traffic stays on this machine and apart from other runs.

Before anything imports rclpy, this picks a ROS domain id nobody else on the machine holds
(an exclusive lock file per id, held for the whole session), restricts discovery to
localhost, and points the ament index at the venv. Subprocesses inherit all of it, so two
test runs side by side never see each other's nodes.
"""

from __future__ import annotations

import fcntl
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BIPED = ROOT / "sim_bridge" / "models" / "biped.xml"
_LOCK_DIR = Path(os.environ.get("TMPDIR", "/tmp"))
_held: list[object] = []


def _acquire_domain_id() -> int:
    for domain in range(10, 101):
        f = open(_LOCK_DIR / f"balance_estimation_ros_domain_{domain}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held.append(f)
        return domain
    raise RuntimeError("no free ROS domain id in 10..100 on this machine")


os.environ["ROS_DOMAIN_ID"] = str(_acquire_domain_id())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    """The bundled biped's Pinocchio model (a test module may define its own ``robot``)."""
    from balance_estimators.robot import load_robot

    return load_robot(BIPED)


@pytest.fixture(scope="module")
def standing(robot):  # type: ignore[no-untyped-def]
    """Pinocchio q of the biped's ``standing`` keyframe."""
    import mujoco

    from balance_estimators.robot import mujoco_to_pinocchio

    mj = mujoco.MjModel.from_xml_path(str(BIPED))
    d = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, d, mj.key("standing").id)
    return mujoco_to_pinocchio(robot, d.qpos, d.qvel).q

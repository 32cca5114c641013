"""nodes/joint_map.py: the cached name map gives the library's (q, v), and the library's errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_estimators.errors import StateError
from balance_estimators.nodes.joint_map import JointMap, JointMapCache
from balance_estimators.robot import load_robot, state_from_joint_state
from sim_bridge.sim import resolve_model


@pytest.fixture(scope="module", params=["biped", "humanoid"])
def robot(request):  # type: ignore[no-untyped-def]
    return load_robot(resolve_model(request.param), root_body="pelvis")


def test_state_equals_state_from_joint_state(robot) -> None:  # type: ignore[no-untyped-def]
    """Random joint values in shuffled name orders, random base pose and twist: same (q, v)."""
    rng = np.random.default_rng(11)
    names = list(robot.joint_names)
    for _ in range(50):
        order = [names[i] for i in rng.permutation(len(names))]
        pos, vel = rng.uniform(-2, 2, len(order)), rng.uniform(-5, 5, len(order))
        quat = rng.normal(size=4)
        quat *= rng.uniform(0.95, 1.05) / np.linalg.norm(quat)  # slightly off unit: normalized
        pose = np.concatenate([rng.normal(size=3), quat])
        twist = rng.normal(size=6)
        ref = state_from_joint_state(
            robot, order, pos, vel, pose[:3], pose[3:], twist[:3], twist[3:], twist_frame="local"
        )
        got = JointMap(robot, order).state(pos, vel, pose, twist)
        np.testing.assert_allclose(got.q, ref.q, rtol=0, atol=1e-15)
        np.testing.assert_allclose(got.v, ref.v, rtol=0, atol=1e-15)
        no_vel = JointMap(robot, order).state(pos, None, pose, twist)
        assert not no_vel.v[6:].any() and np.array_equal(no_vel.v[:6], twist)


def test_bad_values_raise_state_error(robot) -> None:  # type: ignore[no-untyped-def]
    """Wrong lengths, NaN/inf anywhere, a non-unit quaternion: StateError naming the input."""
    names = list(robot.joint_names)
    m = JointMap(robot, names)
    n = len(names)
    pose = np.array([0, 0, 1, 0, 0, 0, 1.0])
    good = (np.zeros(n), np.zeros(n), pose, np.zeros(6))
    m.state(*good)
    bad = {
        "joint positions": (np.zeros(n - 1), *good[1:]),
        "joint velocities": (good[0], np.full(n, math.nan), *good[2:]),
        "base orientation": (*good[:2], np.array([0, 0, 1, 0, 0, 0, 2.0]), good[3]),
        "base pose": (*good[:2], np.array([math.inf, 0, 1, 0, 0, 0, 1.0]), good[3]),
        "base twist": (*good[:3], np.array([0, 0, 0, 0, math.nan, 0])),
    }
    for what, args in bad.items():
        with pytest.raises(StateError, match=what):
            m.state(*args)


def test_cache_keeps_name_errors(robot) -> None:  # type: ignore[no-untyped-def]
    """Unknown, missing or repeated names raise the library's StateError, every time."""
    cache = JointMapCache(robot, size=2)
    names = tuple(robot.joint_names)
    assert cache.get(names) is cache.get(names)
    for bad in (("nope", *names[1:]), names[1:], (names[0], *names)):
        for _ in range(2):
            with pytest.raises(StateError):
                cache.get(bad)

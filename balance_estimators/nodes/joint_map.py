"""Named joint state + base odometry → Pinocchio (q, v) for one fixed joint-name order.

:func:`balance_estimators.robot.state_from_joint_state` checks the names (unknown, missing,
repeated) and maps every joint by name on each call (≈ 70 µs for the biped). A joint-state
publisher sends the same names in the same order every tick, so :class:`JointMap` checks
them once (through that function, so the rules and messages are the library's) and keeps index
arrays; per message only the values are checked (lengths, NaN/inf, unit quaternion) and
scattered. :class:`JointMapCache` keeps the maps (or the name error) per name tuple. The
result equals ``state_from_joint_state(..., twist_frame="local")`` (tested).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import StateError
from balance_estimators.robot import Robot, RobotState, state_from_joint_state

__all__ = ["JointMap", "JointMapCache"]

FloatArray = NDArray[np.float64]
Vector = Sequence[float] | FloatArray


def _floats(x: Vector, n: int, what: str) -> list[float]:
    """``x`` as a list of ``n`` finite floats (StateError naming ``what`` otherwise)."""
    values = x.tolist() if isinstance(x, np.ndarray) else [float(c) for c in x]
    if len(values) != n or (values and isinstance(values[0], list)):
        raise StateError(f"{what} must have length {n}; got shape {np.shape(values)}")
    if not all(map(math.isfinite, values)):
        raise StateError(f"{what} must be finite; got {values}")
    return values


class JointMap:
    """(q, v) from joint values in the order ``names`` plus the base pose and local twist.

    Per message this is plain Python on lists (≈ 20 scalar stores): for a dozen joints that is
    several times cheaper than numpy's per-call overhead on tiny arrays.

    Args:
        robot: the loaded (floating-base) robot.
        names: joint names in message order.

    Raises:
        StateError: unknown, missing or repeated names (the library's message).
    """

    def __init__(self, robot: Robot, names: Sequence[str]) -> None:
        n = len(names)
        state_from_joint_state(robot, list(names), np.zeros(n), np.zeros(n))  # name checks
        self.names = tuple(names)
        self._floating = robot.floating
        self._q0: list[float] = robot.neutral().q.tolist()
        self._nv = robot.model.nv
        known = {j.name: j for j in robot.joints}
        joints = [known[name] for name in names]
        self._bounded = [(k, j.idx_q) for k, j in enumerate(joints) if not j.unbounded]
        self._unbounded = [(k, j.idx_q) for k, j in enumerate(joints) if j.unbounded]
        self._idx_v = [(k, j.idx_v) for k, j in enumerate(joints)]

    def state(
        self,
        position: Vector,
        velocity: Vector | None,
        pose: Vector,
        twist: Vector,
    ) -> RobotState:
        """(q, v) from joint positions (rad, m) and velocities (None → zeros) in ``names``
        order, the base pose (x, y, z, qx, qy, qz, qw) in the world frame and the base twist
        (vx, vy, vz, wx, wy, wz) in the base frame.

        Raises:
            StateError: wrong lengths, NaN/inf, a base quaternion of norm outside (0.9, 1.1).
        """
        n = len(self.names)
        pos = _floats(position, n, "joint positions")
        vel = None if velocity is None else _floats(velocity, n, "joint velocities")
        q = self._q0.copy()
        v = [0.0] * self._nv
        if self._floating:
            p = _floats(pose, 7, "base pose (x, y, z, qx, qy, qz, qw)")
            t = _floats(twist, 6, "base twist (vx, vy, vz, wx, wy, wz)")
            qx, qy, qz, qw = p[3:7]
            norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
            if not 0.9 < norm < 1.1:
                raise StateError(
                    f"base orientation (x, y, z, w) must be a unit quaternion; got norm {norm:.6g}"
                )
            q[0:7] = (p[0], p[1], p[2], qx / norm, qy / norm, qz / norm, qw / norm)
            v[0:6] = t
        for k, i in self._bounded:
            q[i] = pos[k]
        for k, i in self._unbounded:
            q[i], q[i + 1] = math.cos(pos[k]), math.sin(pos[k])
        if vel is not None:
            for k, i in self._idx_v:
                v[i] = vel[k]
        return RobotState(np.array(q), np.array(v))


class JointMapCache:
    """:class:`JointMap` per name tuple (the name error too), at most ``size`` layouts."""

    def __init__(self, robot: Robot, size: int = 8) -> None:
        self._robot = robot
        self._size = size
        self._maps: dict[tuple[str, ...], JointMap | StateError] = {}

    def get(self, names: tuple[str, ...]) -> JointMap:
        """The map for ``names``.

        Raises:
            StateError: unknown, missing or repeated names.
        """
        m = self._maps.get(names)
        if m is None:
            if len(self._maps) >= self._size:
                self._maps.clear()
            try:
                m = JointMap(self._robot, names)
            except StateError as exc:
                m = exc
            self._maps[names] = m
        if isinstance(m, StateError):
            raise m
        return m

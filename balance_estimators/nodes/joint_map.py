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


def _finite(x: FloatArray, n: int, what: str) -> None:
    if x.shape != (n,):
        raise StateError(f"{what} must have length {n}; got {x.shape[0]}")
    # one dot product flags NaN/inf (or magnitudes > 1e150); only then look element-wise
    if not math.isfinite(float(x @ x)) and not np.isfinite(x).all():
        raise StateError(f"{what} must be finite; got {x.tolist()}")


class JointMap:
    """(q, v) from joint values in the order ``names`` plus the base pose and local twist.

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
        self._q0 = robot.neutral().q.copy()
        self._nv = robot.model.nv
        known = {j.name: j for j in robot.joints}
        src_b, dst_b, src_u, dst_u, dst_v = [], [], [], [], []
        for k, name in enumerate(names):
            j = known[name]
            if j.unbounded:
                src_u.append(k)
                dst_u.append(j.idx_q)
            else:
                src_b.append(k)
                dst_b.append(j.idx_q)
            dst_v.append(j.idx_v)
        self._src_b, self._dst_b = np.array(src_b, dtype=int), np.array(dst_b, dtype=int)
        self._src_u, self._dst_u = np.array(src_u, dtype=int), np.array(dst_u, dtype=int)
        self._dst_v = np.array(dst_v, dtype=int)

    def state(
        self,
        position: FloatArray,
        velocity: FloatArray | None,
        pose: FloatArray,
        twist: FloatArray,
    ) -> RobotState:
        """(q, v) from joint positions (rad, m) and velocities (None → zeros) in ``names``
        order, the base pose (x, y, z, qx, qy, qz, qw) in the world frame and the base twist
        (vx, vy, vz, wx, wy, wz) in the base frame.

        Raises:
            StateError: wrong lengths, NaN/inf, a base quaternion of norm outside (0.9, 1.1).
        """
        n = len(self.names)
        pos = np.asarray(position, dtype=float)
        _finite(pos, n, "joint positions")
        q = self._q0.copy()
        v = np.zeros(self._nv)
        if velocity is not None:
            vel = np.asarray(velocity, dtype=float)
            _finite(vel, n, "joint velocities")
            v[self._dst_v] = vel
        if self._floating:
            p = np.asarray(pose, dtype=float)
            t = np.asarray(twist, dtype=float)
            _finite(p[3:7], 4, "base orientation (x, y, z, w)")
            norm = float(np.linalg.norm(p[3:7]))
            if not 0.9 < norm < 1.1:
                raise StateError(
                    f"base orientation (x, y, z, w) must be a unit quaternion; got norm {norm:.6g}"
                )
            _finite(t[0:3], 3, "base linear velocity")
            _finite(t[3:6], 3, "base angular velocity")
            _finite(p[0:3], 3, "base position")
            q[0:3] = p[0:3]
            q[3:7] = p[3:7] / norm
            v[0:6] = t
        q[self._dst_b] = pos[self._src_b]
        if len(self._src_u):
            theta = pos[self._src_u]
            q[self._dst_u] = np.cos(theta)
            q[self._dst_u + 1] = np.sin(theta)
        return RobotState(q, v)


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

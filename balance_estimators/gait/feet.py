"""Feet as the gait controller sees them: which foot, where it is, its sole polygon.

`Foot` mirrors the FOOT_* constants of ``balance_msgs/msg/GaitTargets``. `FootState` is the
measured state of one sole (world frame): its pose, the four corners of its contact surface,
whether it touches the ground and its centre of pressure. Geometry helpers on the horizontal
plane (signed distance of a point to a convex polygon) live here so that every transition
function uses the same one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Foot",
    "FootState",
    "convex_hull_2d",
    "mean_yaw",
    "signed_distance_inside",
]

FloatArray = NDArray[np.float64]


class Foot(IntEnum):
    """A foot label; values are the FOOT_* constants of GaitTargets.msg."""

    NONE = 0
    LEFT = 1
    RIGHT = 2

    @property
    def other(self) -> Foot:
        """The opposite foot (NONE stays NONE)."""
        if self is Foot.LEFT:
            return Foot.RIGHT
        if self is Foot.RIGHT:
            return Foot.LEFT
        return Foot.NONE

    @property
    def label(self) -> str:
        """'left', 'right' or 'none'."""
        return self.name.lower()


@dataclass(frozen=True)
class FootState:
    """Measured state of one sole, world frame.

    Attributes:
        position: sole body origin [m] (the frame the foot pose targets refer to).
        rotation: 3×3 rotation of the sole body.
        corners: (4, 3) corners of the sole's contact surface [m], counter-clockwise seen from
            above in the foot frame.
        in_contact: True if the sole touches the ground (normal force above the sim's threshold).
        normal_force: vertical ground reaction on this foot [N] (0 when not in contact).
        cop: centre of pressure of this foot [m], or None without contact.
    """

    position: FloatArray
    rotation: FloatArray
    corners: FloatArray
    in_contact: bool
    normal_force: float = 0.0
    cop: FloatArray | None = None

    @property
    def centre(self) -> FloatArray:
        """Centre of the sole contact surface [m] (mean of its corners)."""
        return np.asarray(self.corners.mean(axis=0), dtype=float)

    @property
    def yaw(self) -> float:
        """Heading of the foot x axis about world z [rad]."""
        return float(np.arctan2(self.rotation[1, 0], self.rotation[0, 0]))

    @property
    def tilt(self) -> float:
        """Angle between the sole normal (foot z axis) and world z [rad]."""
        return float(np.arccos(np.clip(self.rotation[2, 2], -1.0, 1.0)))

    def clearance(self, ground_height: float = 0.0) -> float:
        """Height of the lowest sole corner above the ground [m]."""
        return float(np.min(self.corners[:, 2]) - ground_height)


def mean_yaw(a: float, b: float) -> float:
    """The mean of two headings [rad] along the shorter arc between them (the arithmetic
    mean is off by π when they straddle ±π, as a turning walk's feet do)."""
    return a + 0.5 * math.remainder(b - a, math.tau)


def convex_hull_2d(points: ArrayLike) -> FloatArray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of horizontal points (n, ≥2)."""
    pts = np.unique(np.asarray(points, dtype=float)[:, :2], axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o: FloatArray, a: FloatArray, b: FloatArray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[FloatArray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[FloatArray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1], dtype=float)


def signed_distance_inside(point: ArrayLike, polygon: ArrayLike) -> float:
    """Signed horizontal distance [m] from `point` to the boundary of a convex polygon.

    Positive inside (distance to the nearest edge), negative outside (minus the distance to
    the polygon). Only x and y are used. The polygon's vertex order does not matter.
    """
    hull = convex_hull_2d(polygon)
    p = np.asarray(point, dtype=float)[:2]
    if len(hull) < 3:
        if len(hull) == 0:
            return -np.inf
        if len(hull) == 1:
            return -float(np.linalg.norm(p - hull[0]))
        a, b = hull[0], hull[1]
        s = np.clip(np.dot(p - a, b - a) / max(float(np.dot(b - a, b - a)), 1e-300), 0.0, 1.0)
        return -float(np.linalg.norm(p - (a + s * (b - a))))
    inside = np.inf
    outside = np.inf
    is_inside = True
    n = len(hull)
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        e = b - a
        length = float(np.linalg.norm(e))
        # Counter-clockwise hull: inside is to the left of every edge.
        signed = float(e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / length
        if signed < 0.0:
            is_inside = False
        inside = min(inside, signed)
        s = np.clip(np.dot(p - a, e) / length**2, 0.0, 1.0)
        outside = min(outside, float(np.linalg.norm(p - (a + s * e))))
    return float(inside) if is_inside else -float(outside)

"""Feet in contact, sole polygons, the support polygon and the COP (thesis section 2.1.2).

The support polygon (SP) is "the shape enclosed by the convex hull connecting every contact
point between a robot and its environment" (section 2.1.2). Here: the convex hull (in the
horizontal plane) of the sole corners of every foot in contact, with each vertex keeping its
world height. Degenerate hulls are kept: one point (point foot) or a segment (knife edge).

Geometry used by the estimators (all lengths in m, points in the world frame):

* :meth:`SupportPolygon.signed_distance` — horizontal signed distance (< 0 inside).
* :meth:`SupportPolygon.closest_point` — closest point on the perimeter (Fig. 4.2b anchor).
* :meth:`SupportPolygon.ray_exit` — furthest intersection of the perimeter with a horizontal
  ray (Fig. 4.2a anchor).
* :func:`cop_from_wrenches` — COP on a horizontal plane from measured contact wrenches.

The per-state path works on small Python lists (a sole has 4–8 corners), which is much faster
than numpy for this size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ModelError

__all__ = [
    "Stance",
    "SupportPolygon",
    "convex_hull_xy",
    "cop_from_wrenches",
    "sole_points_from_mjcf",
    "stance_of",
    "support_polygon",
]

FloatArray = NDArray[np.float64]
_EPS = 1e-12


class Stance(IntEnum):
    """Which feet are in contact; values are BalanceEstimate.STANCE_*."""

    NONE = 0
    LEFT = 1
    RIGHT = 2
    DOUBLE = 3


_STANCES = ((Stance.NONE, Stance.RIGHT), (Stance.LEFT, Stance.DOUBLE))  # [left][right]


def stance_of(left: bool, right: bool) -> Stance:
    """Stance from the two contact flags."""
    return _STANCES[bool(left)][bool(right)]


def convex_hull_xy(points: ArrayLike) -> FloatArray:
    """Convex hull of horizontal points (n, 2) as CCW vertices (k, 2); k = 1 or 2 if degenerate."""
    a = np.asarray(points, dtype=float).reshape(-1, 2)
    if a.shape[0] == 0:
        return np.zeros((0, 2))
    hull = _hull_points([[x, y, 0.0] for x, y in a.tolist()])
    return np.array(hull)[:, :2]


@dataclass(frozen=True)
class SupportPolygon:
    """Convex support polygon: CCW vertices (k, 3) in the world frame, hull taken in (x, y).

    ``k == 0`` means no contact; ``k == 1`` a point; ``k == 2`` a segment.
    """

    vertices: FloatArray
    stance: Stance = Stance.NONE
    _edge_list: list[tuple[float, float, float, float, float, float]] = field(
        default_factory=list, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float).reshape(-1, 3).tolist()
        k = len(v)
        if k == 1:
            edges = [(v[0][0], v[0][1], v[0][2], v[0][0], v[0][1], v[0][2])]
        elif k == 2:
            edges = [(v[0][0], v[0][1], v[0][2], v[1][0], v[1][1], v[1][2])]
        else:
            edges = [(*v[i], *v[(i + 1) % k]) for i in range(k)]
        object.__setattr__(self, "_edge_list", edges)

    @property
    def empty(self) -> bool:
        """True when no foot is in contact."""
        return self.vertices.shape[0] == 0

    @property
    def centroid(self) -> FloatArray:
        """Mean of the vertices, m (3,); zeros if empty."""
        v = self.vertices.tolist()
        if not v:
            return np.zeros(3)
        n = len(v)
        return np.array([sum(x[i] for x in v) / n for i in range(3)])

    def _edges(self) -> list[tuple[float, float, float, float, float, float]]:
        return self._edge_list

    def closest_xy(self, x: float, y: float) -> tuple[float, float, float, float]:
        """Float version of :meth:`closest_point`: (px, py, pz, signed distance)."""
        best = math.inf
        bx_, by_, bz_ = 0.0, 0.0, 0.0
        inside = len(self._edge_list) >= 3
        for ax, ay, az, bx, by, bz in self._edge_list:
            ex = bx - ax
            ey = by - ay
            L2 = ex * ex + ey * ey
            wx = x - ax
            wy = y - ay
            t = (wx * ex + wy * ey) / L2 if L2 > 1e-24 else 0.0
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            dx = wx - t * ex
            dy = wy - t * ey
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
                bx_, by_, bz_ = ax + t * ex, ay + t * ey, az + t * (bz - az)
            if ex * wy - ey * wx < 0.0:
                inside = False
        if best == math.inf:
            return 0.0, 0.0, 0.0, math.inf
        d = math.sqrt(best)
        return bx_, by_, bz_, (-d if inside else d)

    def closest_point(self, point: ArrayLike) -> tuple[FloatArray, float]:
        """Closest perimeter point (3,) to the horizontal position of ``point`` and the signed
        horizontal distance (m, < 0 inside; a point or segment has no inside; inf if empty)."""
        p = np.asarray(point, dtype=float)
        px, py, pz, d = self.closest_xy(float(p[0]), float(p[1]))
        return np.array([px, py, pz]), d

    def signed_distance(self, point: ArrayLike) -> float:
        """Horizontal signed distance to the perimeter, m (< 0 strictly inside); inf if empty."""
        p = np.asarray(point, dtype=float)
        return self.closest_xy(float(p[0]), float(p[1]))[3]

    def contains(self, point: ArrayLike, tol: float = 1e-9) -> bool:
        """Whether the horizontal position of ``point`` is in the polygon (within ``tol`` m)."""
        return self.signed_distance(point) <= tol

    def ray_exit_xy(
        self, ox: float, oy: float, dx: float, dy: float
    ) -> tuple[float, float, float] | None:
        """Float version of :meth:`ray_exit`."""
        n = math.hypot(dx, dy)
        if n <= _EPS or not self._edge_list:
            return None
        dx, dy = dx / n, dy / n
        best_s = -math.inf
        best = (0.0, 0.0, 0.0)
        tol = 1e-9
        for ax, ay, az, bx, by, bz in self._edge_list:
            ex, ey = bx - ax, by - ay
            den = dx * ey - dy * ex
            wx, wy = ax - ox, ay - oy
            if abs(den) <= _EPS:
                # parallel: collinear overlap (or a single point) contributes its far end
                if abs(wx * dy - wy * dx) > tol:
                    continue
                for px, py, pz in ((ax, ay, az), (bx, by, bz)):
                    s = (px - ox) * dx + (py - oy) * dy
                    if s >= -tol and s > best_s:
                        best_s, best = s, (px, py, pz)
                continue
            s = (wx * ey - wy * ex) / den
            t = (wx * dy - wy * dx) / den
            if s >= -tol and -tol <= t <= 1.0 + tol and s > best_s:
                t = min(1.0, max(0.0, t))
                best_s, best = s, (ax + t * ex, ay + t * ey, az + t * (bz - az))
        return None if best_s == -math.inf else best

    def ray_exit(self, origin: ArrayLike, direction: ArrayLike) -> FloatArray | None:
        """Furthest intersection of the perimeter with the horizontal ray origin + s·direction
        (s ≥ 0), as a 3D point on the perimeter; ``None`` if the ray misses the polygon."""
        o = np.asarray(origin, dtype=float)
        d = np.asarray(direction, dtype=float)
        r = self.ray_exit_xy(float(o[0]), float(o[1]), float(d[0]), float(d[1]))
        return None if r is None else np.array(r)


def support_polygon(soles_world: Sequence[Any], stance: Stance = Stance.NONE) -> SupportPolygon:
    """Support polygon of the soles in contact: each an (n_i, 3) array (or a list of [x, y, z]
    lists) of world points, m."""
    pts3: list[list[float]] = []
    for s in soles_world:
        pts3.extend(
            s if isinstance(s, list) else np.asarray(s, dtype=float).reshape(-1, 3).tolist()
        )
    if not pts3:
        return SupportPolygon(np.zeros((0, 3)), Stance.NONE)
    hull = _hull_points(pts3)
    return SupportPolygon(np.array(hull), stance)


def _hull_points(pts3: list[list[float]]) -> list[list[float]]:
    """Monotone chain on [x, y, z] lists (hull in x, y); CCW, collinear points dropped.

    Runs on every state, so it works on Python lists (numpy is slower at this size)."""
    pts = sorted(pts3)
    uniq = [pts[0]]
    for p in pts[1:]:
        q = uniq[-1]
        if abs(p[0] - q[0]) > _EPS or abs(p[1] - q[1]) > _EPS:
            uniq.append(p)
    if len(uniq) <= 2:
        return uniq
    lower: list[list[float]] = []
    for p in uniq:
        while len(lower) >= 2:
            o, a = lower[-2], lower[-1]
            if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > _EPS:
                break
            lower.pop()
        lower.append(p)
    upper: list[list[float]] = []
    for p in reversed(uniq):
        while len(upper) >= 2:
            o, a = upper[-2], upper[-1]
            if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > _EPS:
                break
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    return hull if len(hull) >= 2 else [uniq[0], uniq[-1]]


def cop_from_wrenches(
    points: ArrayLike,
    forces: ArrayLike,
    torques: ArrayLike,
    height: float,
    min_normal_force: float = 1.0,
) -> tuple[FloatArray, bool]:
    """COP on the horizontal plane z = ``height`` from contact wrenches.

    Each contact i acts with force f_i (N) and torque τ_i (N·m) about point p_i (m), world frame.
    With F = Σ f_i and M = Σ (p_i × f_i + τ_i) about the origin, the COP P = (x, y, z0) makes the
    horizontal moment about P vanish: x = (z0 F_x − M_y)/F_z, y = (z0 F_y + M_x)/F_z.

    Returns:
        (cop, valid): ``valid`` is False (and cop = mean of the points) when F_z is below
        ``min_normal_force`` N.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    f = np.asarray(forces, dtype=float).reshape(-1, 3)
    t = np.asarray(torques, dtype=float).reshape(-1, 3)
    if p.shape[0] == 0:
        return np.zeros(3), False
    F = f.sum(axis=0)
    M = (np.cross(p, f) + t).sum(axis=0)
    if not (np.isfinite(F).all() and np.isfinite(M).all()) or F[2] < min_normal_force:
        return p.mean(axis=0), False
    z0 = float(height)
    return np.array([(z0 * F[0] - M[1]) / F[2], (z0 * F[1] + M[0]) / F[2], z0]), True


def sole_points_from_mjcf(path: str | Path, body: str) -> FloatArray:
    """Sole corners (k, 3) of ``body`` in its own frame, from its MJCF collision geometry.

    Boxes contribute their bottom-face corners, spheres their lowest point (centre − r ẑ);
    the points on the lowest level (within 1 mm) are kept and reduced to their convex hull.
    Geoms must be axis-aligned with the body (identity quaternion), as in the bundled models.

    Raises:
        ModelError: the body does not exist or has no box/sphere geometry.
    """
    import mujoco

    mj = mujoco.MjModel.from_xml_path(str(path))
    bid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, body)
    if bid < 0:
        raise ModelError(f'body "{body}" is not in {path}')
    pts: list[list[float]] = []
    for g in range(mj.ngeom):
        if int(mj.geom_bodyid[g]) != bid:
            continue
        pos = mj.geom_pos[g]
        size = mj.geom_size[g]
        gtype = int(mj.geom_type[g])
        if gtype == int(mujoco.mjtGeom.mjGEOM_BOX):
            for sx in (-1.0, 1.0):
                for sy in (-1.0, 1.0):
                    pts.append([pos[0] + sx * size[0], pos[1] + sy * size[1], pos[2] - size[2]])
        elif gtype == int(mujoco.mjtGeom.mjGEOM_SPHERE):
            pts.append([pos[0], pos[1], pos[2] - size[0]])
    if not pts:
        raise ModelError(f'body "{body}" in {path} has no box or sphere geoms to define a sole')
    a = np.asarray(pts, dtype=float)
    low = a[a[:, 2] <= a[:, 2].min() + 1e-3]
    return np.array(_hull_points(low.tolist()))

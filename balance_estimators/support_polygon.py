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

The geometry runs in compiled cores (``hull_core``, ``closest_core``, ``ray_exit_core``, numba)
that the estimator kernels call directly; the methods below wrap them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ModelError

__all__ = [
    "Stance",
    "SupportPolygon",
    "closest_core",
    "convex_hull_xy",
    "cop_from_wrenches",
    "hull_core",
    "ray_exit_core",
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


@njit(cache=True)
def hull_core(points: FloatArray) -> FloatArray:
    """Monotone-chain convex hull of (n, 3) points in (x, y); CCW (k, 3), collinear points
    dropped, k = 1 or 2 for degenerate sets (each vertex keeps its z)."""
    n = points.shape[0]
    if n == 0:
        return np.zeros((0, 3))
    order = np.argsort(points[:, 0] + 0.0)
    # stable insertion pass so equal x are ordered by y (lexicographic sort)
    for i in range(1, n):
        j = i
        while j > 0:
            a, b = order[j - 1], order[j]
            if points[a, 0] == points[b, 0] and points[a, 1] > points[b, 1]:
                order[j - 1], order[j] = b, a
                j -= 1
            else:
                break
    uniq = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        k = order[i]
        if m == 0 or (
            abs(points[k, 0] - points[uniq[m - 1], 0]) > _EPS
            or abs(points[k, 1] - points[uniq[m - 1], 1]) > _EPS
        ):
            uniq[m] = k
            m += 1
    if m <= 2:
        return points[uniq[:m]].copy()
    hull = np.empty(2 * m, dtype=np.int64)
    h = 0
    for sweep in range(2):
        start = h
        for ii in range(m):
            k = uniq[ii] if sweep == 0 else uniq[m - 1 - ii]
            while h - start >= 2:
                o, q = hull[h - 2], hull[h - 1]
                cr = (points[q, 0] - points[o, 0]) * (points[k, 1] - points[o, 1]) - (
                    points[q, 1] - points[o, 1]
                ) * (points[k, 0] - points[o, 0])
                if cr > _EPS:
                    break
                h -= 1
            hull[h] = k
            h += 1
        h -= 1  # the last point of each chain starts the other
    if h < 2:
        return points[np.array([uniq[0], uniq[m - 1]])].copy()
    return points[hull[:h]].copy()


@njit(cache=True)
def closest_core(V: FloatArray, x: float, y: float) -> tuple[float, float, float, float]:
    """Closest perimeter point of the CCW polygon V (k, 3) to (x, y) and the signed horizontal
    distance (m, < 0 inside; k ≤ 2 has no inside; inf if k = 0)."""
    k = V.shape[0]
    if k == 0:
        return 0.0, 0.0, 0.0, math.inf
    best = math.inf
    bx_, by_, bz_ = V[0, 0], V[0, 1], V[0, 2]
    inside = k >= 3
    n_edges = 1 if k <= 2 else k
    for i in range(n_edges):
        j = (i + 1) % k
        ax, ay, az = V[i, 0], V[i, 1], V[i, 2]
        ex, ey, ez = V[j, 0] - ax, V[j, 1] - ay, V[j, 2] - az
        L2 = ex * ex + ey * ey
        wx, wy = x - ax, y - ay
        t = (wx * ex + wy * ey) / L2 if L2 > 1e-24 else 0.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        dx, dy = wx - t * ex, wy - t * ey
        d2 = dx * dx + dy * dy
        if d2 < best:
            best = d2
            bx_, by_, bz_ = ax + t * ex, ay + t * ey, az + t * ez
        if ex * wy - ey * wx < 0.0:
            inside = False
    d = math.sqrt(best)
    return bx_, by_, bz_, (-d if inside else d)


@njit(cache=True)
def ray_exit_core(
    V: FloatArray, ox: float, oy: float, dx: float, dy: float
) -> tuple[bool, float, float, float]:
    """Furthest intersection of the perimeter of V (k, 3) with the horizontal ray
    (ox, oy) + s (dx, dy), s ≥ 0: (hit, x, y, z)."""
    k = V.shape[0]
    n = math.sqrt(dx * dx + dy * dy)
    if n <= _EPS or k == 0:
        return False, 0.0, 0.0, 0.0
    dx, dy = dx / n, dy / n
    best_s = -math.inf
    bx_, by_, bz_ = 0.0, 0.0, 0.0
    tol = 1e-9
    n_edges = 1 if k <= 2 else k
    for i in range(n_edges):
        j = (i + 1) % k
        ax, ay, az = V[i, 0], V[i, 1], V[i, 2]
        bx, by, bz = V[j, 0], V[j, 1], V[j, 2]
        ex, ey = bx - ax, by - ay
        den = dx * ey - dy * ex
        wx, wy = ax - ox, ay - oy
        if abs(den) <= _EPS:
            # parallel: a collinear overlap (or a single point) contributes its far end
            if abs(wx * dy - wy * dx) > tol:
                continue
            for e in range(2):
                px, py, pz = (ax, ay, az) if e == 0 else (bx, by, bz)
                s = (px - ox) * dx + (py - oy) * dy
                if s >= -tol and s > best_s:
                    best_s, bx_, by_, bz_ = s, px, py, pz
            continue
        s = (wx * ey - wy * ex) / den
        t = (wx * dy - wy * dx) / den
        if s >= -tol and -tol <= t <= 1.0 + tol and s > best_s:
            t = min(1.0, max(0.0, t))
            best_s, bx_, by_, bz_ = s, ax + t * ex, ay + t * ey, az + t * (bz - az)
    return best_s > -math.inf, bx_, by_, bz_


def convex_hull_xy(points: ArrayLike) -> FloatArray:
    """Convex hull of horizontal points (n, 2) as CCW vertices (k, 2); k = 1 or 2 if degenerate."""
    a = np.asarray(points, dtype=float).reshape(-1, 2)
    p3 = np.zeros((a.shape[0], 3))
    p3[:, :2] = a
    return np.asarray(hull_core(p3)[:, :2])


@dataclass(frozen=True)
class SupportPolygon:
    """Convex support polygon: CCW vertices (k, 3) in the world frame, hull taken in (x, y).

    ``k == 0`` means no contact; ``k == 1`` a point; ``k == 2`` a segment.
    """

    vertices: FloatArray
    stance: Stance = Stance.NONE

    @property
    def empty(self) -> bool:
        """True when no foot is in contact."""
        return self.vertices.shape[0] == 0

    @property
    def centroid(self) -> FloatArray:
        """Mean of the vertices, m (3,); zeros if empty."""
        return self.vertices.mean(axis=0) if not self.empty else np.zeros(3)

    def closest_xy(self, x: float, y: float) -> tuple[float, float, float, float]:
        """(px, py, pz, signed distance) of the closest perimeter point to (x, y)."""
        return closest_core(self.vertices, x, y)

    def closest_point(self, point: ArrayLike) -> tuple[FloatArray, float]:
        """Closest perimeter point (3,) to the horizontal position of ``point`` and the signed
        horizontal distance (m, < 0 inside; a point or segment has no inside; inf if empty)."""
        p = np.asarray(point, dtype=float)
        px, py, pz, d = closest_core(self.vertices, float(p[0]), float(p[1]))
        return np.array([px, py, pz]), float(d)

    def signed_distance(self, point: ArrayLike) -> float:
        """Horizontal signed distance to the perimeter, m (< 0 strictly inside); inf if empty."""
        return self.closest_point(point)[1]

    def contains(self, point: ArrayLike, tol: float = 1e-9) -> bool:
        """Whether the horizontal position of ``point`` is in the polygon (within ``tol`` m)."""
        return self.signed_distance(point) <= tol

    def ray_exit(self, origin: ArrayLike, direction: ArrayLike) -> FloatArray | None:
        """Furthest intersection of the perimeter with the horizontal ray origin + s·direction
        (s ≥ 0), as a 3D point on the perimeter; ``None`` if the ray misses the polygon."""
        o = np.asarray(origin, dtype=float)
        d = np.asarray(direction, dtype=float)
        hit, x, y, z = ray_exit_core(
            self.vertices, float(o[0]), float(o[1]), float(d[0]), float(d[1])
        )
        return np.array([x, y, z]) if hit else None


def support_polygon(
    soles_world: Sequence[ArrayLike], stance: Stance = Stance.NONE
) -> SupportPolygon:
    """Support polygon of the soles in contact: each an (n_i, 3) array of world points, m."""
    arrays = [np.asarray(s, dtype=float).reshape(-1, 3) for s in soles_world]
    if not arrays or sum(a.shape[0] for a in arrays) == 0:
        return SupportPolygon(np.zeros((0, 3)), Stance.NONE)
    return SupportPolygon(np.ascontiguousarray(hull_core(np.concatenate(arrays))), stance)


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
    low = np.ascontiguousarray(a[a[:, 2] <= a[:, 2].min() + 1e-3])
    return np.asarray(hull_core(low))

"""Ground models: height and normal at a horizontal point, projection along gravity.

The thesis's points live on the ground: the COG ``G := (x_C, y_C, h_G)`` with ``h_G`` the ground
height directly below the COM (section 2.1.1), the ICP/FPE on flat ground (section 2.2), the
SFPE on planar sloped ground through the slope angle β (section 4.1.4, eq. 4.14). Three models:

* :class:`FlatGround` — horizontal plane ``z = height``.
* :class:`InclinedPlane` — a plane through ``point`` with upward unit ``normal``.
* :class:`PlanarRegions` — a list of planar regions (plane + horizontal polygon); a horizontal
  point takes the highest region that contains it, else the region whose polygon is nearest.

All lengths in m; gravity is −z (``k̂`` = +z is "up").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ConfigError

__all__ = [
    "FlatGround",
    "GroundArrays",
    "GroundModel",
    "InclinedPlane",
    "PlanarRegion",
    "PlanarRegions",
    "ground_from_config",
    "ground_height",
    "ground_normal",
    "project",
]

FloatArray = NDArray[np.float64]


class GroundArrays(NamedTuple):
    """A ground model as arrays, for the compiled estimator kernels.

    ``planes`` (R, 6): point (x, y, z) and upward unit normal of each region's plane, m;
    ``polygons`` (R, K, 2): each region's CCW convex horizontal extent (first ``counts[r]``
    rows used); ``counts`` (R,): vertex counts, 0 = unbounded (the plane everywhere).
    """

    planes: FloatArray
    polygons: FloatArray
    counts: NDArray[np.int64]


class GroundModel(Protocol):
    """What every ground model offers (heights in m, unit normals pointing up)."""

    def height(self, x: float, y: float) -> float:
        """Ground height h(x, y) directly below the horizontal point, m."""
        ...

    def normal(self, x: float, y: float) -> tuple[float, float, float]:
        """Upward unit normal of the ground at (x, y)."""
        ...

    def arrays(self) -> GroundArrays:
        """The model as arrays (see :class:`GroundArrays`)."""
        ...


@njit(cache=True)
def polygon_distance(poly: FloatArray, n: int, x: float, y: float) -> float:
    """Signed horizontal distance of (x, y) to the CCW convex polygon ``poly[:n]``, m (< 0 in)."""
    inside = True
    best = math.inf
    for i in range(n):
        ax, ay = poly[i, 0], poly[i, 1]
        j = (i + 1) % n
        ex, ey = poly[j, 0] - ax, poly[j, 1] - ay
        L2 = ex * ex + ey * ey
        t = ((x - ax) * ex + (y - ay) * ey) / L2 if L2 > 0.0 else 0.0
        t = min(1.0, max(0.0, t))
        dx, dy = x - (ax + t * ex), y - (ay + t * ey)
        best = min(best, math.sqrt(dx * dx + dy * dy))
        if ex * (y - ay) - ey * (x - ax) < 0.0:
            inside = False
    return -best if inside else best


@njit(cache=True)
def region_index(planes: FloatArray, polygons: FloatArray, counts: Any, x: float, y: float) -> int:
    """The region supplying the ground at (x, y): the highest containing one, else the nearest."""
    best, best_h, near, near_d = -1, -math.inf, 0, math.inf
    for r in range(planes.shape[0]):
        d = -1.0 if counts[r] == 0 else polygon_distance(polygons[r], counts[r], x, y)
        if d <= 0.0:
            h = plane_height(planes[r], x, y)
            if h > best_h:
                best, best_h = r, h
        elif d < near_d:
            near, near_d = r, d
    return best if best >= 0 else near


@njit(cache=True)
def plane_height(plane: FloatArray, x: float, y: float) -> float:
    """h = p_z − (n_x (x − p_x) + n_y (y − p_y)) / n_z for plane = (p, n), m."""
    return plane[2] - (plane[3] * (x - plane[0]) + plane[4] * (y - plane[1])) / plane[5]


@njit(cache=True)
def ground_height(
    planes: FloatArray, polygons: FloatArray, counts: Any, x: float, y: float
) -> float:
    """Ground height at (x, y) of a :class:`GroundArrays` model, m."""
    if planes.shape[0] == 1 and counts[0] == 0:
        return plane_height(planes[0], x, y)
    return plane_height(planes[region_index(planes, polygons, counts, x, y)], x, y)


@njit(cache=True)
def ground_normal(
    planes: FloatArray, polygons: FloatArray, counts: Any, x: float, y: float
) -> tuple[float, float, float]:
    """Upward unit normal at (x, y) of a :class:`GroundArrays` model."""
    r = 0 if planes.shape[0] == 1 else region_index(planes, polygons, counts, x, y)
    return planes[r, 3], planes[r, 4], planes[r, 5]


def project(ground: GroundModel, point: ArrayLike) -> FloatArray:
    """Projection of a point onto the ground along gravity: (x, y, h(x, y)), m."""
    p = np.asarray(point, dtype=float)
    return np.array([p[0], p[1], ground.height(float(p[0]), float(p[1]))])


def _single_plane(
    point: tuple[float, float, float], normal: tuple[float, float, float]
) -> GroundArrays:
    return GroundArrays(
        np.array([[*point, *normal]], dtype=float), np.zeros((1, 1, 2)), np.zeros(1, dtype=np.int64)
    )


@dataclass(frozen=True)
class FlatGround:
    """Horizontal ground ``z = height`` (m)."""

    height_m: float = 0.0

    def height(self, x: float, y: float) -> float:
        """h(x, y) = height, m."""
        return self.height_m

    def normal(self, x: float, y: float) -> tuple[float, float, float]:
        """(0, 0, 1)."""
        return (0.0, 0.0, 1.0)

    def arrays(self) -> GroundArrays:
        """One unbounded horizontal plane."""
        return _single_plane((0.0, 0.0, float(self.height_m)), (0.0, 0.0, 1.0))

    def project(self, point: ArrayLike) -> FloatArray:
        """(x, y, height)."""
        return project(self, point)


@dataclass(frozen=True)
class InclinedPlane:
    """Plane through ``point`` (m) with upward ``normal`` (normalized; n_z must be > 0)."""

    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal_vector: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal_vector, dtype=float)
        norm = float(np.linalg.norm(n))
        if not (norm > 0.0 and n[2] / norm > 1e-6):
            raise ConfigError(f"ground normal must point up (n_z > 0); got {list(n)}")
        object.__setattr__(self, "normal_vector", tuple(float(c) for c in n / norm))
        object.__setattr__(self, "point", tuple(float(c) for c in self.point))

    def height(self, x: float, y: float) -> float:
        """h = p_z − (n_x (x − p_x) + n_y (y − p_y)) / n_z, m."""
        return float(plane_height(self.arrays().planes[0], x, y))

    def normal(self, x: float, y: float) -> tuple[float, float, float]:
        """The plane's unit normal."""
        return self.normal_vector

    def arrays(self) -> GroundArrays:
        """One unbounded plane."""
        return _single_plane(self.point, self.normal_vector)

    def project(self, point: ArrayLike) -> FloatArray:
        """(x, y, h(x, y))."""
        return project(self, point)


@dataclass(frozen=True)
class PlanarRegion:
    """One planar patch: its plane and its horizontal extent (convex CCW polygon, (k, 2), m)."""

    plane: InclinedPlane
    polygon: FloatArray

    def distance(self, x: float, y: float) -> float:
        """Signed horizontal distance of (x, y) to the region's polygon, m (< 0 inside)."""
        poly = np.ascontiguousarray(self.polygon, dtype=float)
        return float(polygon_distance(poly, poly.shape[0], x, y))


@dataclass(frozen=True)
class PlanarRegions:
    """Piecewise planar ground: the highest containing region, else the nearest one."""

    regions: tuple[PlanarRegion, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not self.regions:
            raise ConfigError("planar regions ground needs at least one region")

    def arrays(self) -> GroundArrays:
        """All regions, polygons padded to the largest vertex count."""
        k = max(r.polygon.shape[0] for r in self.regions)
        polys = np.zeros((len(self.regions), k, 2))
        for i, r in enumerate(self.regions):
            polys[i, : r.polygon.shape[0]] = r.polygon
        planes = np.array([[*r.plane.point, *r.plane.normal_vector] for r in self.regions])
        counts = np.array([r.polygon.shape[0] for r in self.regions], dtype=np.int64)
        return GroundArrays(planes, polys, counts)

    def region_at(self, x: float, y: float) -> PlanarRegion:
        """The region that supplies the ground at (x, y)."""
        a = self.arrays()
        return self.regions[int(region_index(a.planes, a.polygons, a.counts, x, y))]

    def height(self, x: float, y: float) -> float:
        """Height of the supplying region's plane at (x, y), m."""
        a = self.arrays()
        return float(ground_height(a.planes, a.polygons, a.counts, x, y))

    def normal(self, x: float, y: float) -> tuple[float, float, float]:
        """Normal of the supplying region's plane."""
        return self.region_at(x, y).plane.normal_vector

    def heights(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Height at each point, m."""
        xs = np.asarray(x, dtype=float)
        ys = np.asarray(y, dtype=float)
        flat = [
            self.height(float(a), float(b)) for a, b in zip(xs.ravel(), ys.ravel(), strict=True)
        ]
        return np.asarray(flat, dtype=float).reshape(xs.shape)

    def project(self, point: ArrayLike) -> FloatArray:
        """(x, y, h(x, y))."""
        return project(self, point)


def _vec3(value: Any, what: str) -> tuple[float, float, float]:
    try:
        a = [float(c) for c in value]
    except (TypeError, ValueError):
        raise ConfigError(f"{what} must be a list of 3 numbers; got {value!r}") from None
    if len(a) != 3:
        raise ConfigError(f"{what} must be a list of 3 numbers; got {value!r}")
    return (a[0], a[1], a[2])


def _flat_regions(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Regions from ROS-style flat arrays: ``region_points`` [x, y, z, …], ``region_normals``
    [nx, ny, nz, …], ``region_polygon_sizes`` [k0, k1, …], ``region_polygons`` [x, y, …]."""
    pts = [float(x) for x in cfg.get("region_points", ())]
    nrm = [float(x) for x in cfg.get("region_normals", ())]
    sizes = [int(k) for k in cfg.get("region_polygon_sizes", ())]
    poly = [float(x) for x in cfg.get("region_polygons", ())]
    n = len(sizes)
    if len(pts) != 3 * n or len(nrm) != 3 * n or len(poly) != 2 * sum(sizes):
        raise ConfigError(
            f"ground regions: expected 3·{n} region_points/normals and 2·{sum(sizes)} "
            f"region_polygons values; got {len(pts)}, {len(nrm)}, {len(poly)}"
        )
    out: list[dict[str, Any]] = []
    off = 0
    for i, k in enumerate(sizes):
        xy = [[poly[off + 2 * j], poly[off + 2 * j + 1]] for j in range(k)]
        off += 2 * k
        out.append(
            {"point": pts[3 * i : 3 * i + 3], "normal": nrm[3 * i : 3 * i + 3], "polygon": xy}
        )
    return out


def ground_from_config(cfg: Mapping[str, Any]) -> GroundModel:
    """Build a ground model from a parameter mapping.

    ``{"type": "flat", "height": h}``, ``{"type": "inclined", "point": [x, y, z],
    "normal": [nx, ny, nz]}``, or ``{"type": "regions", "regions": [{"point": …, "normal": …,
    "polygon": [[x, y], …]}, …]}`` (or the flat ROS-parameter form of :func:`_flat_regions`).
    Each polygon is made convex and CCW.

    Raises:
        ConfigError: unknown type or malformed values.
    """
    kind = str(cfg.get("type", "flat"))
    if kind == "flat":
        return FlatGround(float(cfg.get("height", 0.0)))
    if kind == "inclined":
        return InclinedPlane(
            _vec3(cfg.get("point", (0, 0, 0)), "ground.point"),
            _vec3(cfg.get("normal", (0, 0, 1)), "ground.normal"),
        )
    if kind == "regions":
        from balance_estimators.support_polygon import convex_hull_xy

        regions: list[PlanarRegion] = []
        raw: Sequence[Mapping[str, Any]] = cfg.get("regions", ()) or _flat_regions(cfg)
        for i, r in enumerate(raw):
            poly = np.asarray(r.get("polygon", ()), dtype=float)
            if poly.ndim != 2 or poly.shape[0] < 3 or poly.shape[1] != 2:
                raise ConfigError(f"ground.regions[{i}].polygon must be ≥3 [x, y] points")
            plane = InclinedPlane(
                _vec3(r.get("point", (0, 0, 0)), f"ground.regions[{i}].point"),
                _vec3(r.get("normal", (0, 0, 1)), f"ground.regions[{i}].normal"),
            )
            regions.append(PlanarRegion(plane, convex_hull_xy(poly)))
        return PlanarRegions(tuple(regions))
    raise ConfigError(f'ground.type must be "flat", "inclined" or "regions"; got "{kind}"')

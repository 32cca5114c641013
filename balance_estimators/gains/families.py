"""Parameterized mechanism families: parameter maps, bounds and key-pose generators.

A family is the "model + parameters x + parameter map + key poses" of section 5.4. The
built-in families (all ``x`` are ratios, the gains being invariant to total mass and, for
the angular gains, total length -- section 5.3):

* ``ip2``  2-link planar IP, x = [m1/m, c1/l1, l1, l2] (m = 1, m2 = m − m1, c2/l2 = 1),
  bounds ε = 0.1 (section 6.1.1), poses (q1, q2) in Table 6.1;
* ``ip3``  3-link planar IP, x = [m1/m, c1/l1, l1, m2/m, c2/l2, l2, l3] (c3/l3 = 1,
  m3 = m − m1 − m2 ≥ ε enforced by projection, inside the optimizer's box), poses
  (q1, q2, q3) in Table 6.1;
* ``biped3`` 3-link planar biped with identical legs, x = [m1/m, c1/l1, l1, l2]
  (m2 = m − 2 m1, c2/l2 = 1, c1 measured from the foot, c1/l1 ≤ 1 − ε); poses
  (q1, q2, q3): stance leg from vertical, body angle from vertical, swing hip angle
  relative to the stance leg, "flipped so that 0 points down" (legs together) --
  section 6.1. (Of the readings tried -- swing leg relative to the body or to the
  stance leg, body angle absolute or relative -- this one reproduces the interior Gω
  optimum of Table 6.3, l2/l1 = 3.10, on the same 7-point grid that reproduces
  Table 6.4's l1 = .115; see test/gains/test_tables.py.)
* ``biped5_2d`` 2D 5-link biped, Table 6.5, m = 50 kg, l = 2 m; poses [qp, qb, ql, qk]
  (Fig. 6.2a, stance knee 0), ranges (6.1); default key poses sampled on the step
  trajectories (6.3) as section 6.2.2 prescribes;
* ``biped5_3d`` 3D 5-link biped, Table 6.7, m = 50 kg, l = 1 m, hip width 0.2·l; poses
  [qpx, qpy, qbx, qby, qlx, qly, qk] relative to the vertical, ranges (6.5).

Every family also has the physical range of each parameter (``Family.limits``: masses and
lengths positive, COMs on their links, radii of gyration ≥ 0); designs and optimizer
bounds outside it raise :class:`~balance_estimators.errors.GainError` naming the parameter.

Planar families live in the thesis's x–y plane (y up, joints about z); the 3D biped is
z-up with the walking direction +y and the swing leg on the −x side: rotations about x are
pitch (sagittal), about y roll (frontal).

3D 5-link biped joints (actuated order, used by the input weights (6.8)):
``[stance knee, stance hip pitch, stance hip roll, swing hip roll, swing hip pitch,
swing knee]`` -- the universal hips' thigh-side axis is pitch, the body-side axis roll,
which makes ``W_a = 6·diag(1, 1/9, 1/4, 1/4, 1/9, 1)`` symmetric between the legs. Pose
angles "relative to the vertical" are converted per axis: stance hip = body − passive,
swing hip = leg − body (exact in the sagittal and frontal planes, a small-angle
composition otherwise). Links are slender rods: ``I_i = m_i r_i² diag(1, 1, 0)`` in 3D,
``I_zz = m_i r_i²`` in 2D; the 6.1 families are point masses (Featherstone's models).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from math import inf

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains.hbar import HBar, hbar
from balance_estimators.gains.mechanism import Mechanism, build_mechanism
from balance_estimators.gains.poses import check_poses, latin_hypercube, uniform_grid
from balance_estimators.gains.step import STEP_LOWER, STEP_UPPER, step_trajectory
from balance_estimators.gains.tree import KinematicTree, impulse_terms

__all__ = [
    "FAMILIES",
    "IP2",
    "IP3",
    "Biped3",
    "Biped5Planar",
    "Biped5Spatial",
    "Family",
    "Limit",
    "LinkSpec",
    "get_family",
]

FloatArray = NDArray[np.float64]
EPS = 0.1  # ε of section 6.1
_X = np.array([1.0, 0.0, 0.0])
_Y = np.array([0.0, 1.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class LinkSpec:
    """One joint + body of a tree: parent index, joint axis, joint offset in the parent
    frame (m), body mass (kg), COM in the joint frame (m), inertia about the COM (kg·m²)."""

    name: str
    parent: int
    axis: FloatArray
    offset: tuple[float, float, float]
    mass: float
    com: tuple[float, float, float]
    inertia: FloatArray


def _tree(
    links: list[LinkSpec], n_passive: int, planar: bool, spherical_contact: bool = False
) -> KinematicTree:
    return KinematicTree(
        parent=tuple(lk.parent for lk in links),
        axis=np.array([lk.axis for lk in links], dtype=np.float64),
        offset=np.array([lk.offset for lk in links], dtype=np.float64),
        mass=np.array([lk.mass for lk in links], dtype=np.float64),
        com=np.array([lk.com for lk in links], dtype=np.float64),
        inertia=np.array([lk.inertia for lk in links], dtype=np.float64),
        n_passive=n_passive,
        planar=planar,
        joint_names=tuple(lk.name for lk in links),
        spherical_contact=spherical_contact,
    )


def _rod(mass: float, r: float, planar: bool) -> FloatArray:
    inertia = mass * r * r
    return np.diag([0.0, 0.0, inertia]) if planar else np.diag([inertia, inertia, 0.0])


_POINT = np.zeros((3, 3))


@dataclass(frozen=True)
class Limit:
    """The physically meaningful range of one design parameter.

    ``lower < x < upper``, with ``≤`` on a side marked closed; ``reason`` says what the
    range keeps physical (e.g. "m2 = m − m1 > 0"). Section 6.1 defines the ratios as
    ``0 < mi/m < 1``, ``0 < li`` and ``0 < ci/li ≤ 1``.
    """

    lower: float = -inf
    upper: float = inf
    lower_closed: bool = False
    upper_closed: bool = False
    reason: str = ""

    def contains(self, value: float) -> bool:
        """True when ``value`` is inside the range."""
        above = value >= self.lower if self.lower_closed else value > self.lower
        below = value <= self.upper if self.upper_closed else value < self.upper
        return bool(above and below)

    def describe(self, name: str) -> str:
        """The range as text, e.g. ``0 < m1/m < 1``."""
        low = f"{self.lower:g} {'≤' if self.lower_closed else '<'} "
        high = f" {'≤' if self.upper_closed else '<'} {self.upper:g}"
        if self.upper == inf:  # one-sided: "l1 > 0"
            return f"{name} {'≥' if self.lower_closed else '>'} {self.lower:g}"
        return f"{low if self.lower > -inf else ''}{name}{high}"


_LENGTH = Limit(0.0, reason="a link length must be positive")
_COM_ON_LINK = Limit(0.0, 1.0, upper_closed=True,
                     reason="the COM on its link, away from the joint (section 6.1)")  # fmt: skip
_COM_INSIDE = Limit(0.0, 1.0, reason="the COM strictly inside its link: a COM on a joint with "
                    "no rotational inertia makes the joint-space inertia singular")  # fmt: skip
_RADIUS = Limit(0.0, lower_closed=True, reason="a radius of gyration cannot be negative")


class Family(ABC):
    """A parameterized mechanism family (section 5.4).

    Attributes (class level): ``name``, ``planar``, ``parameter_names``, ``lower``/``upper``
    (default parameter bounds), ``nominal`` (a feasible design), ``limits`` (the physical
    range of each parameter; empty: unchecked), ``pose_names``, ``pose_lower``/``pose_upper``
    (key-pose ranges, rad), ``actuated_names``.
    """

    name: str = ""
    description: str = ""
    planar: bool = True
    parameter_names: tuple[str, ...] = ()
    lower: FloatArray = np.zeros(0)
    upper: FloatArray = np.zeros(0)
    nominal: FloatArray = np.zeros(0)
    limits: tuple[Limit, ...] = ()
    pose_names: tuple[str, ...] = ()
    pose_lower: FloatArray = np.zeros(0)
    pose_upper: FloatArray = np.zeros(0)
    actuated_names: tuple[str, ...] = ()

    @property
    def n_parameters(self) -> int:
        """Number of design parameters."""
        return len(self.parameter_names)

    @property
    def pose_dim(self) -> int:
        """Dimension of a key pose."""
        return len(self.pose_names)

    @property
    def na(self) -> int:
        """Number of actuated joints."""
        return len(self.actuated_names)

    def check_parameters(self, x: ArrayLike | None) -> FloatArray:
        """Validate a parameter vector (None or empty: the nominal design).

        Raises:
            GainError: naming ``parameters`` on a wrong size or non-finite values, and the
                parameter when it is outside its physical range (:attr:`limits`, e.g. a
                mass ratio giving a negative mass).
        """
        if x is None or np.asarray(x).size == 0:
            return self.nominal.copy()
        X = np.asarray(x, dtype=np.float64).ravel()
        if X.size != self.n_parameters:
            raise GainError(
                f'parameters: family "{self.name}" expects {self.n_parameters} values '
                f"({', '.join(self.parameter_names)}); got {X.size}"
            )
        if not np.all(np.isfinite(X)):
            raise GainError("parameters: expected finite values")
        self._check_limits(X, "parameters: ")
        return X

    def check_box(self, lower: FloatArray, upper: FloatArray) -> None:
        """Check that a parameter box (``lower ≤ upper``, finite) is physical and contains a
        feasible design: both ends of every interval inside :attr:`limits` (the limits are
        intervals, so the whole box is), and the family's coupled constraints satisfiable.

        Raises:
            GainError: naming ``bounds`` and the parameter (and constraint).
        """
        self._check_limits(lower, "bounds: min of ")
        self._check_limits(upper, "bounds: max of ")

    def _check_limits(self, x: FloatArray, prefix: str) -> None:
        for name, limit, value in zip(self.parameter_names, self.limits, x, strict=False):
            if not limit.contains(float(value)):
                reason = f" ({limit.reason})" if limit.reason else ""
                raise GainError(
                    f"{prefix}{name} = {float(value):g} is outside its physical range; "
                    f"expected {limit.describe(name)}{reason}"
                )

    def repair(
        self, x: FloatArray, lower: FloatArray | None = None, upper: FloatArray | None = None
    ) -> FloatArray:
        """Project ``x`` onto the family's feasible set within the box ``[lower, upper]``
        (None: the default bounds, widened to contain ``x``); the identity for box-only
        families. A parameter with equal bounds is never moved.

        Raises:
            GainError: when no point of the box is feasible.
        """
        return x

    @abstractmethod
    def tree(self, x: FloatArray) -> KinematicTree:
        """The parameter map X of section 5.4: the mechanism for parameters ``x``."""

    @abstractmethod
    def joint_angles(self, poses: FloatArray) -> FloatArray:
        """Tree joint angles (N, nv) for key poses (N, pose_dim) (rad)."""

    def derived(self, x: FloatArray) -> dict[str, float]:
        """The full parameter table row (derived and fixed ratios included)."""
        return dict(zip(self.parameter_names, (float(v) for v in x), strict=True))

    def default_poses(self) -> FloatArray:
        """The family's default key poses Q."""
        return self.key_poses("grid", 9)

    def key_poses(self, method: str = "grid", n: int = 9, seed: int = 0) -> FloatArray:
        """Key poses spanning the pose ranges: ``grid`` (n per joint) or ``lhs`` (n poses)."""
        if method == "grid":
            return uniform_grid(self.pose_lower, self.pose_upper, n)
        if method == "lhs":
            return latin_hypercube(self.pose_lower, self.pose_upper, n, seed)
        raise GainError(f'poses: key-pose method "{method}" is unknown; expected grid or lhs')

    def check_poses(self, poses: ArrayLike | None) -> FloatArray:
        """Validate key poses (None: :meth:`default_poses`)."""
        if poses is None or np.asarray(poses).size == 0:
            return self.default_poses()
        return check_poses(poses, self.pose_dim, self.name)

    def hbar(self, x: FloatArray, poses: FloatArray) -> HBar:
        """Batched H-bar blocks (eq. 5.1) of all key poses in one vectorised computation."""
        return hbar(impulse_terms(self.tree(x), self.joint_angles(poses)))

    def mechanism(self, x: FloatArray, virtual: bool = True) -> Mechanism:
        """The Pinocchio model of design ``x`` (virtual joints 0 of eq. 2.12 optional)."""
        return build_mechanism(self.tree(x), virtual=virtual)


class IP2(Family):
    """2-link planar inverted pendulum, section 6.1.1 (point masses)."""

    name = "ip2"
    description = "2-link planar inverted pendulum (section 6.1.1)"
    parameter_names = ("m1/m", "c1/l1", "l1", "l2")
    lower = np.array([EPS, EPS, EPS, EPS])
    upper = np.array([1 - EPS, 1.0, 1.0, 1.0])
    nominal = np.array([0.5, 1.0, 0.5, 0.5])
    limits = (
        Limit(0.0, 1.0, reason="m1 and m2 = m − m1 must be positive masses"),
        _COM_ON_LINK, _LENGTH, _LENGTH,
    )  # fmt: skip
    pose_names = ("q1", "q2")
    pose_lower = np.array([-np.pi / 4, -np.pi / 2])
    pose_upper = np.array([np.pi / 4, np.pi / 2])
    actuated_names = ("q2",)

    def tree(self, x: FloatArray) -> KinematicTree:
        m1, c1, l1, l2 = x
        return _tree(
            [
                LinkSpec("q1", -1, _Z, (0, 0, 0), m1, (0, c1 * l1, 0), _POINT),
                LinkSpec("q2", 0, _Z, (0, l1, 0), 1.0 - m1, (0, l2, 0), _POINT),
            ],
            1,
            True,
        )

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        return np.asarray(poses, dtype=np.float64)

    def derived(self, x: FloatArray) -> dict[str, float]:
        m1, c1, l1, l2 = (float(v) for v in x)
        return {"m1/m": m1, "c1/l1": c1, "l1": l1, "m2/m": 1 - m1, "c2/l2": 1.0, "l2": l2}


_IP3_MASS_CAP = 1.0 - EPS  # m1 + m2 ≤ 1 − ε: the third mass m3 ≥ ε (section 6.1.3)
_IP3_MASS = Limit(0.0, 1.0, reason="a positive mass; m3 = m − m1 − m2 > 0 is checked too")


def _check_ip3_masses(lower: FloatArray) -> None:
    """Raise unless a box with these minima has a design with m3 = m − m1 − m2 ≥ ε."""
    if lower[0] + lower[3] > _IP3_MASS_CAP:
        raise GainError(
            f"bounds: no design in the box satisfies m3/m = 1 − m1/m − m2/m ≥ ε = {EPS:g}: "
            f"min m1/m + min m2/m = {lower[0] + lower[3]:g} > {_IP3_MASS_CAP:g}"
        )


def _project_capped_sum(y: FloatArray, lo: FloatArray, hi: FloatArray, cap: float) -> FloatArray:
    """Euclidean projection of ``y`` onto ``{lo ≤ z ≤ hi, Σ z ≤ cap}`` (``Σ lo ≤ cap``).

    The projection is ``z(λ) = clip(y − λ, lo, hi)`` with the smallest ``λ ≥ 0`` giving
    ``Σ z(λ) ≤ cap``; ``Σ z(λ)`` is piecewise linear and non-increasing in ``λ``, so ``λ``
    is found exactly between its breakpoints (coordinates that reach a bound are on it).
    """

    def total(lam: float) -> float:
        return float(np.sum(np.clip(y - lam, lo, hi)))

    points = np.unique(np.concatenate([[0.0], np.maximum(y - hi, 0.0), np.maximum(y - lo, 0.0)]))
    prev = 0.0
    for lam in points:
        if total(lam) <= cap:
            s0, s1 = total(prev), total(lam)
            t = prev if s0 == s1 else prev + (s0 - cap) / (s0 - s1) * (lam - prev)
            return np.asarray(np.clip(y - t, lo, hi))
        prev = lam
    return np.asarray(lo.copy())  # pragma: no cover - Σ lo ≤ cap makes the last point feasible


class IP3(Family):
    """3-link planar inverted pendulum, section 6.1.3 (point masses)."""

    name = "ip3"
    description = "3-link planar inverted pendulum (section 6.1.3)"
    parameter_names = ("m1/m", "c1/l1", "l1", "m2/m", "c2/l2", "l2", "l3")
    lower = np.full(7, EPS)
    upper = np.array([1 - 2 * EPS, 1.0, 1.0, 1 - 2 * EPS, 1.0, 1.0, 1.0])
    nominal = np.array([1 / 3, 1.0, 0.3, 1 / 3, 1.0, 0.3, 0.3])
    limits = (
        _IP3_MASS, _COM_ON_LINK, _LENGTH, _IP3_MASS,
        _COM_ON_LINK, _LENGTH, _LENGTH,
    )  # fmt: skip
    pose_names = ("q1", "q2", "q3")
    pose_lower = np.array([-np.pi / 4, -np.pi / 2, -np.pi / 2])
    pose_upper = np.array([np.pi / 4, np.pi / 2, np.pi / 2])
    actuated_names = ("q2", "q3")

    def check_parameters(self, x: ArrayLike | None) -> FloatArray:
        """Validate a parameter vector; also m3/m = 1 − m1/m − m2/m > 0 (a design with
        0 < m3 < ε is then projected by :meth:`repair`)."""
        X = super().check_parameters(x)
        m3 = 1.0 - X[0] - X[3]
        if m3 <= 0.0:
            raise GainError(
                f"parameters: m1/m = {X[0]:g} and m2/m = {X[3]:g} leave m3/m = 1 − m1/m − m2/m "
                f"= {m3:g}; expected m1/m + m2/m < 1 (a positive third mass)"
            )
        return X

    def check_box(self, lower: FloatArray, upper: FloatArray) -> None:
        super().check_box(lower, upper)
        _check_ip3_masses(lower)

    def repair(
        self, x: FloatArray, lower: FloatArray | None = None, upper: FloatArray | None = None
    ) -> FloatArray:
        """Euclidean projection of (m1, m2) onto ``m1 + m2 ≤ 1 − ε`` (m3 ≥ ε) within the box
        ``[lower, upper]`` (None: the default bounds widened to contain ``x``, i.e. ``m_i ≥
        min(ε, m_i)``); the other parameters are unchanged.

        Raises:
            GainError: naming m1/m, m2/m when the box has no point with m1 + m2 ≤ 1 − ε.
        """
        x = np.array(x, dtype=np.float64)
        lo = np.minimum(self.lower, x) if lower is None else np.asarray(lower, dtype=np.float64)
        hi = np.maximum(self.upper, x) if upper is None else np.asarray(upper, dtype=np.float64)
        idx = [0, 3]
        _check_ip3_masses(lo)
        m = np.clip(x[idx], lo[idx], hi[idx])
        if m[0] + m[1] > _IP3_MASS_CAP + 1e-12:
            m = _project_capped_sum(x[idx], lo[idx], hi[idx], _IP3_MASS_CAP)
        x[idx] = m
        return x

    def tree(self, x: FloatArray) -> KinematicTree:
        m1, c1, l1, m2, c2, l2, l3 = x
        return _tree(
            [
                LinkSpec("q1", -1, _Z, (0, 0, 0), m1, (0, c1 * l1, 0), _POINT),
                LinkSpec("q2", 0, _Z, (0, l1, 0), m2, (0, c2 * l2, 0), _POINT),
                LinkSpec("q3", 1, _Z, (0, l2, 0), 1 - m1 - m2, (0, l3, 0), _POINT),
            ],
            1,
            True,
        )

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        return np.asarray(poses, dtype=np.float64)

    def derived(self, x: FloatArray) -> dict[str, float]:
        m1, c1, l1, m2, c2, l2, l3 = (float(v) for v in x)
        return {
            "m1/m": m1, "c1/l1": c1, "l1": l1, "m2/m": m2, "c2/l2": c2, "l2": l2,
            "m3/m": 1 - m1 - m2, "c3/l3": 1.0, "l3": l3,
        }  # fmt: skip


class Biped3(Family):
    """3-link planar biped with identical legs, section 6.1.2 (point masses).

    Tree: stance leg (passive contact) → {body (actuated, pose angle from the vertical),
    swing leg (actuated, hung from the hip, angle relative to the stance leg)}.
    """

    name = "biped3"
    description = "3-link planar biped (section 6.1.2)"
    parameter_names = ("m1/m", "c1/l1", "l1", "l2")
    lower = np.full(4, EPS)
    upper = np.array([(1 - EPS) / 2, 1 - EPS, 1.0, 1.0])
    nominal = np.array([0.25, 0.5, 0.5, 0.5])
    limits = (
        Limit(0.0, 0.5, reason="legs m1 and body m2 = m − 2 m1 must be positive masses"),
        Limit(0.0, 1.0, reason="the leg COM strictly inside the leg: at the hip (c1/l1 = 1) "
              "the swing leg has no inertia about its hip"),
        _LENGTH, _LENGTH,
    )  # fmt: skip
    pose_names = ("q1", "q2", "q3")
    pose_lower = np.array([-np.pi / 4, -np.pi / 2, -np.pi / 2])
    pose_upper = np.array([np.pi / 4, np.pi / 2, np.pi / 2])
    actuated_names = ("q2", "q3")

    def tree(self, x: FloatArray) -> KinematicTree:
        m1, c1, l1, l2 = x
        return _tree(
            [
                LinkSpec("q1", -1, _Z, (0, 0, 0), m1, (0, c1 * l1, 0), _POINT),
                LinkSpec("q2", 0, _Z, (0, l1, 0), 1 - 2 * m1, (0, l2, 0), _POINT),
                LinkSpec("q3", 0, _Z, (0, l1, 0), m1, (0, -(1 - c1) * l1, 0), _POINT),
            ],
            1,
            True,
        )

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        P = np.asarray(poses, dtype=np.float64)
        return np.stack([P[:, 0], P[:, 1] - P[:, 0], P[:, 2]], axis=1)

    def derived(self, x: FloatArray) -> dict[str, float]:
        m1, c1, l1, l2 = (float(v) for v in x)
        return {"m1/m": m1, "c1/l1": c1, "l1": l1, "m2/m": 1 - 2 * m1, "c2/l2": 1.0, "l2": l2}


_FIVE_LINK_NAMES = (
    "mb/m", "lb/l", "mt/ml", "lt/ll", "cb/lb", "ct/lt", "cs/ls", "rb/lb", "rt/lt", "rs/ls",
)  # fmt: skip
_FIVE_LINK_LOWER = np.array([1 / 2, 1 / 4, 1 / 4, 1 / 3, 1 / 4, 1 / 4, 1 / 4, 0, 0, 0])
_FIVE_LINK_UPPER = np.array([3 / 4, 1 / 2, 3 / 4, 2 / 3, 3 / 4, 3 / 4, 3 / 4, 2 / 3, 2 / 3, 2 / 3])
_FIVE_LINK_LIMITS = (
    Limit(0.0, 1.0, reason="body mb and leg ml = (m − mb)/2 must be positive masses"),
    Limit(0.0, 1.0, reason="body lb and leg ll = l − lb must be positive lengths"),
    Limit(0.0, 1.0, reason="thigh mt and shank ms = ml − mt must be positive masses"),
    Limit(0.0, 1.0, reason="thigh lt and shank ls = ll − lt must be positive lengths"),
    _COM_INSIDE,
    _COM_INSIDE,
    _COM_INSIDE,
    _RADIUS,
    _RADIUS,
    _RADIUS,
)


@dataclass(frozen=True)
class FiveLinkGeometry:
    """Absolute link properties of a 5-link biped from the ratios of Table 6.5/6.7."""

    mb: float
    mt: float
    ms: float
    lb: float
    lt: float
    ls: float
    cb: float
    ct: float
    cs: float
    rb: float
    rt: float
    rs: float

    @classmethod
    def from_ratios(cls, x: FloatArray, m: float, length: float) -> FiveLinkGeometry:
        """Parameter map X (section 6.2.1): m = mb + 2 ml, l = lb + ll."""
        mb, lb = x[0] * m, x[1] * length
        ml, ll = (m - mb) / 2, length - lb
        mt, lt = x[2] * ml, x[3] * ll
        ms, ls = ml - mt, ll - lt
        return cls(
            mb=mb, mt=mt, ms=ms, lb=lb, lt=lt, ls=ls,
            cb=x[4] * lb, ct=x[5] * lt, cs=x[6] * ls, rb=x[7] * lb, rt=x[8] * lt, rs=x[9] * ls,
        )  # fmt: skip


class Biped5Planar(Family):
    """2D 5-link biped of section 6.2 (Table 6.5, Fig. 6.2), m = 50 kg, l = 2 m.

    Tree: stance shank (passive contact) → stance knee → stance thigh → {body, swing hip →
    swing thigh → swing knee → swing shank}; ``qb`` and ``ql`` are measured from the stance
    thigh (Fig. 6.2a). COM fractions are measured from each link's lower end (the hip for
    the body), which puts Table 6.6's "leg mass near the foot, thigh COM near the hip" at
    ``cs/ls = 1/4``, ``ct/lt = 3/4``.
    """

    name = "biped5_2d"
    description = "2D 5-link biped (section 6.2, Table 6.5)"
    mass = 50.0
    length = 2.0
    parameter_names = _FIVE_LINK_NAMES
    lower = _FIVE_LINK_LOWER
    upper = _FIVE_LINK_UPPER
    nominal = 0.5 * (_FIVE_LINK_LOWER + _FIVE_LINK_UPPER)
    limits = _FIVE_LINK_LIMITS
    pose_names = ("qp", "qb", "ql", "qk")
    pose_lower = np.array([-np.pi / 6, -np.pi / 4, -np.pi / 3, 0.0])
    pose_upper = np.array([np.pi / 6, np.pi / 4, np.pi / 3, np.pi / 3])
    actuated_names = ("stance_knee", "body", "swing_hip", "swing_knee")

    def geometry(self, x: FloatArray) -> FiveLinkGeometry:
        """Absolute masses (kg), lengths, COMs and radii of gyration (m)."""
        return FiveLinkGeometry.from_ratios(x, self.mass, self.length)

    def tree(self, x: FloatArray) -> KinematicTree:
        g = self.geometry(x)
        return _tree(
            [
                LinkSpec("contact", -1, _Z, (0, 0, 0), g.ms, (0, g.cs, 0), _rod(g.ms, g.rs, True)),
                LinkSpec("stance_knee", 0, _Z, (0, g.ls, 0), g.mt, (0, g.ct, 0),
                         _rod(g.mt, g.rt, True)),
                LinkSpec("body", 1, _Z, (0, g.lt, 0), g.mb, (0, g.cb, 0), _rod(g.mb, g.rb, True)),
                LinkSpec("swing_hip", 1, _Z, (0, g.lt, 0), g.mt, (0, -(g.lt - g.ct), 0),
                         _rod(g.mt, g.rt, True)),
                LinkSpec("swing_knee", 3, _Z, (0, -g.lt, 0), g.ms, (0, -(g.ls - g.cs), 0),
                         _rod(g.ms, g.rs, True)),
            ],
            1,
            True,
        )  # fmt: skip

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        """[qp, 0, −qb, −ql, qk]: qb, ql are measured clockwise ("from swing to stance")."""
        P = np.asarray(poses, dtype=np.float64)
        z = np.zeros(P.shape[0])
        return np.stack([P[:, 0], z, -P[:, 1], -P[:, 2], P[:, 3]], axis=1)

    def step_poses(self, n_step: int = 3, n_time: int = 9) -> FloatArray:
        """Key poses on the step trajectories (6.3): an ``n_step``³ grid of (θp, θk, θb),
        ``n_time`` samples per step (section 6.2.2)."""
        steps = uniform_grid(STEP_LOWER, STEP_UPPER, n_step)
        traj = step_trajectory(steps, np.linspace(0.0, 1.0, n_time))
        return traj.q.reshape(-1, 4)

    def default_poses(self) -> FloatArray:
        return self.step_poses()

    def key_poses(self, method: str = "grid", n: int = 5, seed: int = 0) -> FloatArray:
        if method == "step":
            return self.step_poses(n_time=n)
        return super().key_poses(method, n, seed)


class Biped5Spatial(Family):
    """3D 5-link biped of section 6.3 (Table 6.7, Fig. 6.4), m = 50 kg, l = 1 m, lh = 0.2 l.

    Passive spherical contact, stance knee, universal stance hip (pitch, roll), body with
    the hip offset, universal swing hip (roll, pitch), swing knee. The contact's pose is
    written as x-y-z rotations (qpx, qpy, 0), but its velocity coordinates are the
    stance shank's angular velocity (``KinematicTree.spherical_contact``), so the gains
    stay exact at and near the Euler singularity qpy = ±π/2.
    """

    name = "biped5_3d"
    description = "3D 5-link biped (section 6.3, Table 6.7)"
    planar = False
    mass = 50.0
    length = 1.0
    hip_width = 0.2
    parameter_names = _FIVE_LINK_NAMES
    lower = _FIVE_LINK_LOWER
    upper = _FIVE_LINK_UPPER
    nominal = 0.5 * (_FIVE_LINK_LOWER + _FIVE_LINK_UPPER)
    limits = _FIVE_LINK_LIMITS
    pose_names = ("qpx", "qpy", "qbx", "qby", "qlx", "qly", "qk")
    pose_lower = np.array([-np.pi / 6, -np.pi / 18, -np.pi / 12, -np.pi / 18, -np.pi / 3,
                           -np.pi / 9, 0.0])  # fmt: skip
    pose_upper = np.array([np.pi / 6, np.pi / 9, np.pi / 12, np.pi / 18, np.pi / 3,
                           np.pi / 18, np.pi / 3])  # fmt: skip
    actuated_names = ("stance_knee", "stance_hip_pitch", "stance_hip_roll", "swing_hip_roll",
                      "swing_hip_pitch", "swing_knee")  # fmt: skip

    def geometry(self, x: FloatArray) -> FiveLinkGeometry:
        """Absolute masses (kg), lengths, COMs and radii of gyration (m)."""
        return FiveLinkGeometry.from_ratios(x, self.mass, self.length)

    def tree(self, x: FloatArray) -> KinematicTree:
        g = self.geometry(x)
        lh = self.hip_width * self.length
        return _tree(
            [
                LinkSpec("contact_x", -1, _X, (0, 0, 0), 0.0, (0, 0, 0), _POINT),
                LinkSpec("contact_y", 0, _Y, (0, 0, 0), 0.0, (0, 0, 0), _POINT),
                LinkSpec("contact_z", 1, _Z, (0, 0, 0), g.ms, (0, 0, g.cs),
                         _rod(g.ms, g.rs, False)),
                LinkSpec("stance_knee", 2, _X, (0, 0, g.ls), g.mt, (0, 0, g.ct),
                         _rod(g.mt, g.rt, False)),
                LinkSpec("stance_hip_pitch", 3, _X, (0, 0, g.lt), 0.0, (0, 0, 0), _POINT),
                LinkSpec("stance_hip_roll", 4, _Y, (0, 0, 0), g.mb, (-lh / 2, 0, g.cb),
                         _rod(g.mb, g.rb, False)),
                LinkSpec("swing_hip_roll", 5, _Y, (-lh, 0, 0), 0.0, (0, 0, 0), _POINT),
                LinkSpec("swing_hip_pitch", 6, _X, (0, 0, 0), g.mt, (0, 0, -(g.lt - g.ct)),
                         _rod(g.mt, g.rt, False)),
                LinkSpec("swing_knee", 7, _X, (0, 0, -g.lt), g.ms, (0, 0, -(g.ls - g.cs)),
                         _rod(g.ms, g.rs, False)),
            ],
            3,
            False,
            spherical_contact=True,
        )  # fmt: skip

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        """Tree angles from pose angles relative to the vertical (per-axis differences)."""
        P = np.asarray(poses, dtype=np.float64)
        qpx, qpy, qbx, qby, qlx, qly, qk = P.T
        z = np.zeros(P.shape[0])
        return np.stack([qpx, qpy, z, z, qbx - qpx, qby - qpy, qly - qby, qlx - qbx, -qk], axis=1)

    def default_poses(self) -> FloatArray:
        return self.key_poses("lhs", 512, seed=0)

    def step_poses(self, n: int = 9) -> FloatArray:
        """Poses along one nominal swing phase within ranges (6.5) (for Fig. 6.6).

        The stance leg pitches from π/6 behind to π/6 ahead of the foot, the swing leg from
        π/4 behind to π/4 ahead, the knee flexes to π/3 at midswing, with a constant lateral
        lean π/18 over the stance foot and the swing foot π/18 inwards.
        """
        s = np.linspace(0.0, 1.0, n)
        qpx = np.pi / 6 * (1 - 2 * s)
        qlx = -np.pi / 4 * (1 - 2 * s)
        qk = np.pi / 3 * np.sin(np.pi * s)
        z = np.zeros(n)
        return np.stack([qpx, z + np.pi / 18, z, z, qlx, z - np.pi / 18, qk], axis=1)


#: The built-in families by name.
FAMILIES: dict[str, type[Family]] = {
    cls.name: cls for cls in (IP2, IP3, Biped3, Biped5Planar, Biped5Spatial)
}


def get_family(family: str | Family) -> Family:
    """A family instance by name (or the instance itself).

    Raises:
        GainError: naming ``family`` when it is unknown.
    """
    if isinstance(family, Family):
        return family
    cls = FAMILIES.get(str(family))
    if cls is None:
        raise GainError(f'family "{family}" is unknown; known families: {", ".join(FAMILIES)}')
    return cls()

"""All six balance points from one robot state (ICP, DCM, FPE, 3D FPE, GFPE, SFPE).

:class:`BalanceEstimator` owns a Pinocchio data object and the configuration; one call of
:meth:`BalanceEstimator.estimate` does one ``pin.ccrba`` (COM, centroidal momentum and inertia,
and the joint placements used for the soles), then one call of the compiled kernel
:func:`_state_core`, which builds the support polygon of the feet in contact and evaluates every
enabled estimator on the shared centroidal state through each module's compiled core (the same
code the module's public function runs). The result,
:class:`BalanceEstimateResult`, maps 1:1 onto ``balance_msgs/BalanceEstimate`` (field names
match; each point is a :class:`BalancePoint` like ``balance_msgs/BalancePoint``).

:meth:`BalanceEstimator.estimate_batch` evaluates arrays of states for offline analysis and
returns arrays (:class:`BatchEstimate`).
"""

from __future__ import annotations

import math
import os
import time
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numba
import numpy as np
import pinocchio as pin
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import centroidal_core
from balance_estimators.dcm import dcm_core
from balance_estimators.errors import ConfigError, StateError
from balance_estimators.fpe import DEFAULT_PHI_MAX, planar_fpe_core, project_core
from balance_estimators.fpe3d import fpe3d_core
from balance_estimators.gfpe import gfpe_core
from balance_estimators.ground import FlatGround, GroundModel, ground_from_config, ground_height
from balance_estimators.icp import icp_core
from balance_estimators.robot import Robot, load_robot
from balance_estimators.sfpe import DEFAULT_ALPHA_MAX, AngularMomentumModel, sfpe_core
from balance_estimators.status import Status
from balance_estimators.support_polygon import (
    Stance,
    hull_core,
    sole_points_from_mjcf,
    stance_of,
)

__all__ = [
    "ESTIMATORS",
    "SWING_LEG_MODELS",
    "WALKING_SWING_LEG",
    "BalanceEstimateResult",
    "BalanceEstimator",
    "BalancePoint",
    "BatchEstimate",
    "EstimatorConfig",
    "FootConfig",
    "SwingLegMix",
    "SwingLegModel",
    "config_from_params",
    "estimator_from_yaml",
    "parse_swing_leg",
    "swing_leg_arg",
]

FloatArray = NDArray[np.float64]
ESTIMATORS = ("icp", "dcm", "fpe", "fpe3d", "gfpe", "sfpe")
SwingLegModel = Literal["moving", "locked", "lateral"]
SWING_LEG_MODELS: tuple[SwingLegModel, ...] = ("moving", "locked", "lateral")
WALKING_SWING_LEG = "lateral,sfpe=locked"
"""The default swing-leg models of the walking estimate (:func:`parse_swing_leg`;
config/estimator.yaml ``momentum.walking_swing_leg``): the ICP, DCM, FPE, 3D FPE and GFPE
see the lifted leg's sideways momentum removed, the SFPE the leg locked (README "The SFPE
walker's points with the leg locked")."""


class BalancePoint(NamedTuple):
    """One balance point (balance_msgs/BalancePoint): name, point (m, (3,)), flags, status."""

    name: str
    point: FloatArray
    valid: bool
    step_needed: bool
    status: Status


@dataclass(frozen=True)
class FootConfig:
    """A foot: its body name and sole corners (k, 3) in the body frame, m (None → from MJCF)."""

    body: str
    sole: FloatArray | None = None


@dataclass(frozen=True)
class EstimatorConfig:
    """Parameters of the estimator suite (see config/estimator.yaml for the ROS names).

    Attributes:
        enabled: estimators to evaluate (others report Status.DISABLED).
        gravity: g, m/s².
        dcm_time_constant: b, s (None → sqrt(h/g) from the current COM height).
        fpe_plane_normal: horizontal normal n̂ of the planar FPE's vertical plane.
        fpe_plane_frame: "world" (n̂ fixed in the world) or "base" (n̂ yawed with the root).
        phi_max: bound of the FPE leg angle φ, rad.
        alpha_max: bound of the SFPE/GFPE half leg separation α, rad.
        final_theta, final_omega: SFPE desired final state θ*, ω* (rad, rad/s).
        angular_momentum: SFPE momentum model, "thesis" or "measured".
        swing_leg: the momentum the balance points see in single support: "moving" (the
            thesis: the whole robot's h_G) or "locked": h_G − A_G[:, s] v_s, the robot's
            centroidal momentum with the lifted leg's joints s (those that carry the lifted
            foot but not the stance foot) held still, i.e. the swing leg carried rigidly by
            the body, the single body the estimators model; or "lateral": only the sideways
            linear momentum of A_G[:, s] v_s is removed (its part across the stance foot's
            horizontal heading); the swing leg's forward swing and its angular momentum still
            count. The reported COM velocity and angular momentum stay the whole
            robot's. Double support and flight: no change.
        ground: the ground model.
        left_foot, right_foot: foot bodies and soles.
        contact_min_normal_force: normal force (N) above which a foot counts as in contact
            when only wrenches are known (see :meth:`BalanceEstimator.contacts_from_forces`).
    """

    enabled: frozenset[str] = frozenset(ESTIMATORS)
    gravity: float = 9.81
    dcm_time_constant: float | None = None
    fpe_plane_normal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fpe_plane_frame: str = "base"
    phi_max: float = DEFAULT_PHI_MAX
    alpha_max: float = DEFAULT_ALPHA_MAX
    final_theta: float = 0.0
    final_omega: float = 0.0
    angular_momentum: AngularMomentumModel = "thesis"
    swing_leg: SwingLegModel = "moving"
    ground: GroundModel = field(default_factory=FlatGround)
    left_foot: FootConfig = FootConfig("left_foot")
    right_foot: FootConfig = FootConfig("right_foot")
    contact_min_normal_force: float = 5.0

    @property
    def feet(self) -> tuple[FootConfig, FootConfig]:
        """(left_foot, right_foot), in the order of the contact flags."""
        return (self.left_foot, self.right_foot)

    def __post_init__(self) -> None:
        unknown = set(self.enabled) - set(ESTIMATORS)
        if unknown:
            raise ConfigError(f"unknown estimators {sorted(unknown)}; known: {list(ESTIMATORS)}")
        if not self.gravity > 0.0:
            raise ConfigError(f"gravity must be > 0 m/s²; got {self.gravity}")
        if not 0.0 < self.phi_max < math.pi / 2:
            raise ConfigError(f"phi_max must be in (0, π/2) rad; got {self.phi_max}")
        if not 0.0 < self.alpha_max < math.pi / 2:
            raise ConfigError(f"alpha_max must be in (0, π/2) rad; got {self.alpha_max}")
        if self.dcm_time_constant is not None and not self.dcm_time_constant > 0.0:
            raise ConfigError(
                f"dcm_time_constant must be > 0 s or unset; got {self.dcm_time_constant}"
            )
        if self.fpe_plane_frame not in ("world", "base"):
            raise ConfigError(
                f'fpe_plane_frame must be "world" or "base"; got "{self.fpe_plane_frame}"'
            )
        if self.angular_momentum not in ("thesis", "measured"):
            raise ConfigError(
                f'angular_momentum must be "thesis" or "measured"; got "{self.angular_momentum}"'
            )
        if self.swing_leg not in SWING_LEG_MODELS:
            raise ConfigError(
                f'swing_leg must be one of {list(SWING_LEG_MODELS)}; got "{self.swing_leg}"'
            )
        n = self.fpe_plane_normal
        if math.hypot(n[0], n[1]) <= 0.0:
            raise ConfigError(f"fpe_plane_normal needs a horizontal part; got {list(n)}")


class BalanceEstimateResult(NamedTuple):
    """Every balance point from one state (balance_msgs/BalanceEstimate, field for field).

    Units: m, m/s, N·m·s, rad/s, J, rad, s. ``support_polygon`` is (k, 3) CCW world vertices.
    """

    com: FloatArray
    com_velocity: FloatArray
    angular_momentum: FloatArray
    average_angular_velocity: FloatArray
    cog: FloatArray
    cop: FloatArray
    cop_valid: bool
    support_polygon: FloatArray
    stance: Stance
    anchor: FloatArray
    icp: BalancePoint
    dcm: BalancePoint
    fpe: BalancePoint
    fpe3d: BalancePoint
    gfpe: BalancePoint
    sfpe: BalancePoint
    sfpe_energy: float
    sfpe_threshold: float
    sfpe_alpha: float
    compute_time: float

    @property
    def points(self) -> tuple[BalancePoint, ...]:
        """The six points in ESTIMATORS order."""
        return (self.icp, self.dcm, self.fpe, self.fpe3d, self.gfpe, self.sfpe)


@dataclass(frozen=True)
class BatchEstimate:
    """Batched results: N states × the six points in ESTIMATORS order.

    Attributes:
        points: (N, 6, 3) m.  valid, step_needed: (N, 6) bool.  status: (N, 6) uint8.
        com, com_velocity, angular_momentum, cog, anchor: (N, 3).
        stance: (N,) uint8.  sfpe_energy, sfpe_threshold, sfpe_alpha: (N,).
    """

    points: FloatArray
    valid: NDArray[np.bool_]
    step_needed: NDArray[np.bool_]
    status: NDArray[np.uint8]
    com: FloatArray
    com_velocity: FloatArray
    angular_momentum: FloatArray
    cog: FloatArray
    anchor: FloatArray
    stance: NDArray[np.uint8]
    sfpe_energy: FloatArray
    sfpe_threshold: FloatArray
    sfpe_alpha: FloatArray


_STATUS = tuple(Status(i) for i in range(len(Status)))
_DISABLED = int(Status.DISABLED)
_N_EXTRA = 19  # v_C (3), ω_C (3), G (3), cop (3), cop_valid, Â0 (3), E0, m g l0, α


@njit(cache=True)
def _state_core(
    mass: float,
    com: FloatArray,
    hg: FloatArray,
    inertia: FloatArray,
    m_left: FloatArray,
    m_right: FloatArray,
    left: bool,
    right: bool,
    cop: FloatArray,
    has_cop: bool,
    quat_xyzw: FloatArray,
    sole_left: FloatArray,
    sole_right: FloatArray,
    enabled: NDArray[np.bool_],
    fpe_normal: FloatArray,
    fpe_base: bool,
    b: float,
    g: float,
    phi_max: float,
    alpha_max: float,
    theta_star: float,
    omega_star: float,
    measured: bool,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    pts: FloatArray,
    extra: FloatArray,
) -> FloatArray:
    """All six points of one state, from Pinocchio's outputs; fills ``pts`` (6, 6) with
    (x, y, z, valid, step_needed, status) per estimator and ``extra`` (_N_EXTRA,); returns the
    support polygon (k, 3)."""
    vcom, k_c, omega_c = centroidal_core(mass, hg, inertia)
    # soles in contact → world → support polygon
    nl = sole_left.shape[0] if left else 0
    nr = sole_right.shape[0] if right else 0
    soles = np.empty((nl + nr, 3))
    for i in range(nl + nr):
        M = m_left if i < nl else m_right
        p = sole_left[i] if i < nl else sole_right[i - nl]
        for r_ in range(3):
            soles[i, r_] = M[r_, 0] * p[0] + M[r_, 1] * p[1] + M[r_, 2] * p[2] + M[r_, 3]
    poly = hull_core(soles)
    cx, cy = com[0], com[1]
    gz = ground_height(planes, polygons, counts, cx, cy)
    for e in range(6):
        pts[e, 0], pts[e, 1], pts[e, 2] = cx, cy, gz
        pts[e, 3], pts[e, 4], pts[e, 5] = 0.0, 0.0, _DISABLED
    if enabled[0]:
        x, y, z, ok, st, code = icp_core(com, vcom, planes, polygons, counts, g, poly, True)
        pts[0, 0], pts[0, 1], pts[0, 2], pts[0, 3], pts[0, 4], pts[0, 5] = x, y, z, ok, st, code
    if enabled[1]:
        r = dcm_core(com, vcom, b, planes, polygons, counts, g, poly, True)
        pts[1, 0], pts[1, 1], pts[1, 2] = r[3], r[4], r[5]
        pts[1, 3], pts[1, 4], pts[1, 5] = r[7], r[8], r[9]
    if enabled[2]:
        nx, ny = fpe_normal[0], fpe_normal[1]
        if fpe_base:
            qx, qy, qz, qw = quat_xyzw[0], quat_xyzw[1], quat_xyzw[2], quat_xyzw[3]
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            c, s = math.cos(yaw), math.sin(yaw)
            nx, ny = c * nx - s * ny, s * nx + c * ny
        hd, v, ic, w, ux, uy, _, _ = project_core(vcom, omega_c, inertia, nx, ny)
        x, y, z, _, ok, st, code = planar_fpe_core(
            mass, com[2] - gz, hd, v, ic, w, cx, cy, gz, ux, uy, g, phi_max, poly, True
        )
        pts[2, 0], pts[2, 1], pts[2, 2], pts[2, 3], pts[2, 4], pts[2, 5] = x, y, z, ok, st, code
    if enabled[3]:
        x, y, z, _, ok, st, code, _, _ = fpe3d_core(
            mass, com, vcom, k_c, omega_c, inertia, gz, g, phi_max, poly, True
        )
        pts[3, 0], pts[3, 1], pts[3, 2], pts[3, 3], pts[3, 4], pts[3, 5] = x, y, z, ok, st, code
    if enabled[4]:
        r4 = gfpe_core(mass, com, vcom, cop, has_cop, poly, planes, polygons, counts, g, alpha_max)
        pts[4, 0], pts[4, 1], pts[4, 2], pts[4, 3], pts[4, 4], pts[4, 5] = r4[0:6]
    extra[0:3] = vcom
    extra[3:6] = omega_c
    extra[6], extra[7], extra[8] = cx, cy, gz
    if has_cop:
        extra[9:12] = cop
    elif poly.shape[0] > 0:
        for i in range(3):
            extra[9 + i] = poly[:, i].mean()
    else:
        extra[9], extra[10], extra[11] = cx, cy, gz
    extra[12] = has_cop
    extra[13], extra[14], extra[15] = cx, cy, gz
    extra[16] = extra[17] = extra[18] = 0.0
    if enabled[5]:
        r5 = sfpe_core(
            mass, com, vcom, k_c, inertia, poly, planes, polygons, counts, b, g, alpha_max,
            theta_star, omega_star, measured,
        )  # fmt: skip
        pts[5, 0], pts[5, 1], pts[5, 2], pts[5, 3], pts[5, 4], pts[5, 5] = r5[0:6]
        extra[16], extra[17], extra[18] = r5[6], r5[7], r5[8]
        extra[13], extra[14], extra[15] = r5[9], r5[10], r5[11]
    return poly


def _batch_rows(
    mass: float,
    com: FloatArray,
    hg: FloatArray,
    inertia: FloatArray,
    m_left: FloatArray,
    m_right: FloatArray,
    contacts: NDArray[np.bool_],
    cops: FloatArray,
    has_cop: bool,
    quats: FloatArray,
    sole_left: FloatArray,
    sole_right: FloatArray,
    enabled: NDArray[np.bool_],
    fpe_normal: FloatArray,
    fpe_base: bool,
    b: float,
    g: float,
    phi_max: float,
    alpha_max: float,
    theta_star: float,
    omega_star: float,
    measured: bool,
    planes: FloatArray,
    polygons: FloatArray,
    counts: NDArray[np.int64],
    pts: FloatArray,
    extra: FloatArray,
) -> None:
    """:func:`_state_core` over N rows. Compiled twice (below): ``prange`` is a plain ``range``
    in the serial build, which never starts numba's thread pool (safe in processes that fork
    afterwards), and splits the rows over numba's threads in the ``parallel=True`` build."""
    for i in prange(com.shape[0]):
        _state_core(
            mass, com[i], hg[i], inertia[i], m_left[i], m_right[i], contacts[i, 0],
            contacts[i, 1], cops[i], has_cop, quats[i], sole_left, sole_right, enabled,
            fpe_normal, fpe_base, b, g, phi_max, alpha_max, theta_star, omega_star, measured,
            planes, polygons, counts, pts[i], extra[i],
        )  # fmt: skip


def _compiled(py_func: Any, name: str, **flags: Any) -> Any:
    """``njit(cache=True, **flags)`` of a copy of ``py_func`` named ``name``.

    numba's cache index is keyed on a function's qualified name, line and bytecode, not on the
    compile flags: two builds of one function would share (and overwrite) one cache entry, and
    a process could load the parallel build as the serial one. Distinct names keep them apart.
    """
    f = types.FunctionType(
        py_func.__code__, py_func.__globals__, name, py_func.__defaults__, py_func.__closure__
    )
    f.__qualname__ = name
    f.__doc__ = py_func.__doc__
    return njit(cache=True, **flags)(f)


_batch_core_serial = _compiled(_batch_rows, "_batch_core_serial")
_batch_core_parallel = _compiled(_batch_rows, "_batch_core_parallel", parallel=True)


class BalanceEstimator:
    """The estimator suite for one robot: ``estimate`` (one state) and ``estimate_batch``.

    Both run the same compiled kernel (:func:`_state_core`, which calls each estimator
    module's core) after Pinocchio's ``ccrba``. The kernel is compiled on first use and cached
    on disk (numba ``cache=True``): call :meth:`warm_up` before real-time use. One instance
    owns one ``pin.Data``: use one instance per thread.

    Args:
        robot: the loaded robot (free-flyer model).
        config: suite parameters.

    Raises:
        ConfigError: the robot has no free flyer, or a foot body is missing or has no sole.
    """

    def __init__(self, robot: Robot, config: EstimatorConfig | None = None) -> None:
        if not robot.floating:
            raise ConfigError(f"{robot.source}: the estimators need a free-flyer root joint")
        self.robot = robot
        self.config = config or EstimatorConfig()
        self.data = robot.create_data()
        cfg = self.config
        feet: list[tuple[int, FloatArray]] = []
        forward: list[FloatArray] = []
        for foot in (cfg.left_foot, cfg.right_foot):
            if not robot.model.existFrame(foot.body):
                raise ConfigError(f'foot body "{foot.body}" is not in the model {robot.source}')
            fid = robot.model.getFrameId(foot.body)
            frame = robot.model.frames[fid]
            if foot.sole is not None:
                sole = np.asarray(foot.sole, dtype=float).reshape(-1, 3)
            else:
                try:
                    sole = sole_points_from_mjcf(robot.source, foot.body)
                except Exception as exc:
                    raise ConfigError(f'no sole polygon for "{foot.body}": {exc}') from None
            # sole corners in the parent joint frame: oMi · (frame.placement · p)
            pl = frame.placement
            local = sole @ np.asarray(pl.rotation).T + np.asarray(pl.translation)
            feet.append((int(frame.parentJoint), np.ascontiguousarray(local)))
            forward.append(np.array(pl.rotation[:, 0], dtype=float))  # foot x̂, joint frame
        (self._jl, self._sole_l), (self._jr, self._sole_r) = feet
        self._foot_x = (forward[0], forward[1])
        chain_l, chain_r = (set(robot.model.supports[j]) for j in (self._jl, self._jr))
        # velocity indices of each leg: the joints that carry its foot but not the other one
        self._leg_v = (
            _velocity_indices(robot.model, chain_l - chain_r),
            _velocity_indices(robot.model, chain_r - chain_l),
        )
        self._lock = cfg.swing_leg != "moving"
        self._lateral = cfg.swing_leg == "lateral"
        self._enabled = np.array([name in cfg.enabled for name in ESTIMATORS])
        n = cfg.fpe_plane_normal
        self._fpe_n = np.array([n[0], n[1]], dtype=float)
        self._ground = cfg.ground.arrays()
        self._b = 0.0 if cfg.dcm_time_constant is None else float(cfg.dcm_time_constant)
        self._args = (
            self._sole_l, self._sole_r, self._enabled, self._fpe_n,
            cfg.fpe_plane_frame == "base", self._b, cfg.gravity, cfg.phi_max, cfg.alpha_max,
            cfg.final_theta, cfg.final_omega, cfg.angular_momentum == "measured",
            self._ground.planes, self._ground.polygons, self._ground.counts,
        )  # fmt: skip

    def with_swing_leg(self, swing_leg: str) -> BalanceEstimator | SwingLegMix | None:
        """A suite like this one but for the swing-leg model `swing_leg`, for a second
        estimate of the same states (:meth:`reestimate`): one model
        (``EstimatorConfig.swing_leg``), or a model per estimator as parsed by
        :func:`parse_swing_leg` ("lateral,sfpe=locked": the SFPE's point from the locked
        leg, the others' from the lateral one; a :class:`SwingLegMix`). None for "" or
        this suite's own model for every estimator: the points are these."""
        base, per_estimator = parse_swing_leg(swing_leg)
        if not swing_leg.strip():
            return None
        models = {name: per_estimator.get(name, base) for name in ESTIMATORS}
        if all(m == self.config.swing_leg for m in models.values()):
            return None
        if len(set(models.values())) == 1:
            (model,) = set(models.values())
            return BalanceEstimator(self.robot, replace(self.config, swing_leg=model))
        return SwingLegMix(self, models)

    def reestimate(
        self,
        result: BalanceEstimateResult,
        q: ArrayLike,
        v: ArrayLike,
        contacts: Sequence[bool],
        cop: ArrayLike | None = None,
    ) -> BalanceEstimateResult:
        """This suite's estimate of the state that `result` is the estimate of, by a suite
        that differs only in the swing-leg model (:meth:`with_swing_leg`): the models differ
        in single support only, so elsewhere `result` itself, not computed again."""
        if bool(contacts[0]) == bool(contacts[1]):
            return result
        return self.estimate(q, v, contacts, cop)

    def warm_up(self) -> None:
        """Compile (or load from the on-disk cache) the kernels by running one neutral state
        through :meth:`estimate` and :meth:`estimate_batch`; seconds the first time."""
        s = self.robot.neutral()
        self.estimate(s.q, s.v, (True, True))
        self.estimate_batch(s.q[None, :], s.v[None, :])

    def _seen_momentum(self, hg: FloatArray, v: FloatArray, left: bool, right: bool) -> FloatArray:
        """The h_G the balance points see (``config.swing_leg``): in single support with
        "locked", h_G − A_G[:, s] v_s for the lifted leg's velocity indices s (``self.data``
        holds this state's ``ccrba``); with "lateral" only the linear momentum of A_G[:, s] v_s
        across the stance foot's horizontal heading x̂ (along ẑ × x̂; ``self.data.oMi`` holds
        the state's placements); else `hg` itself."""
        if not self._lock or left == right:
            return hg
        s = self._leg_v[1] if left else self._leg_v[0]
        leg = self.data.Ag[:, s] @ v[s]
        if self._lateral:
            # the stance foot's heading: steady through the swing (the pelvis yaw wobbles)
            joint, foot_x = (self._jl, self._foot_x[0]) if left else (self._jr, self._foot_x[1])
            heading = (self.data.oMi[joint].rotation @ foot_x)[0:2]
            norm = math.hypot(heading[0], heading[1])
            fwd = np.array([1.0, 0.0]) if norm < 1e-9 else heading / norm
            side = np.array([-fwd[1], fwd[0]])
            part = np.zeros(6)
            part[0:2] = side * float(side @ leg[0:2])
            leg = part
        return np.asarray(hg - leg, dtype=float)

    def contacts_from_forces(self, left_fz: float, right_fz: float) -> tuple[bool, bool]:
        """Contact flags from the feet's normal forces (N) and ``contact_min_normal_force``."""
        f = self.config.contact_min_normal_force
        return (left_fz > f, right_fz > f)

    # -- one state ---------------------------------------------------------------------------
    def estimate(
        self,
        q: ArrayLike,
        v: ArrayLike,
        contacts: Sequence[bool] = (True, True),
        cop: ArrayLike | None = None,
    ) -> BalanceEstimateResult:
        """All balance points from one Pinocchio state.

        Args:
            q: configuration (nq), free flyer first (quaternion x, y, z, w).
            v: velocity (nv), free-flyer twist in the root frame.
            contacts: (left, right) contact flags.
            cop: measured COP (3,) in m, or None (then the SP vertex mean stands in,
                cop_valid False).

        Invalid input (wrong sizes, NaN/inf) gives every point Status.INVALID_INPUT; it never
        raises and never returns NaN.
        """
        t0 = time.perf_counter()
        qa = np.asarray(q, dtype=float)
        va = np.asarray(v, dtype=float)
        model, data = self.robot.model, self.data
        cop_a = _NO_COP if cop is None else np.asarray(cop, dtype=float)
        # one dot product per vector flags NaN/inf (and absurd magnitudes > 1e150) cheaply
        if (
            qa.shape != (model.nq,)
            or va.shape != (model.nv,)
            or cop_a.shape != (3,)
            or len(contacts) != 2
            or not math.isfinite(float(qa @ qa) + float(va @ va) + float(cop_a @ cop_a))
        ):
            return self._invalid(t0)
        pin.ccrba(model, data, qa, va)
        ig = data.Ig
        mass = float(ig.mass)
        com = data.com[0].copy()
        hg = data.hg.vector
        pts = np.empty((6, 6))
        extra = np.empty(_N_EXTRA)
        left, right = bool(contacts[0]), bool(contacts[1])
        seen = self._seen_momentum(hg, va, left, right)
        poly = _state_core(
            mass, com, seen, ig.inertia, data.oMi[self._jl].homogeneous,
            data.oMi[self._jr].homogeneous, left, right, cop_a, cop is not None, qa[3:7],
            *self._args, pts, extra,
        )  # fmt: skip
        if seen is not hg:
            _report_whole_robot(extra, mass, hg, ig.inertia)
        return _result(pts, extra, com, hg[3:6].copy(), poly, stance_of(left, right), t0)

    def _invalid(self, t0: float) -> BalanceEstimateResult:
        z = np.zeros(3)
        pts = {n: BalancePoint(n, z.copy(), False, False, Status.INVALID_INPUT) for n in ESTIMATORS}
        return BalanceEstimateResult(
            z, z, z, z, z, z, False, np.zeros((0, 3)), Stance.NONE, z,
            pts["icp"], pts["dcm"], pts["fpe"], pts["fpe3d"], pts["gfpe"], pts["sfpe"],
            0.0, 0.0, 0.0, time.perf_counter() - t0,
        )  # fmt: skip

    # -- many states -------------------------------------------------------------------------
    def estimate_batch(
        self,
        qs: ArrayLike,
        vs: ArrayLike,
        contacts: ArrayLike | None = None,
        cops: ArrayLike | None = None,
        workers: int = 1,
    ) -> BatchEstimate:
        """Evaluate N states: ``qs`` (N, nq), ``vs`` (N, nv), ``contacts`` (N, 2) bool
        (default both feet), ``cops`` (N, 3) m or None. Rows with invalid input get
        Status.INVALID_INPUT.

        Pinocchio runs row by row; the estimators run in the compiled kernel over all rows,
        on ``workers`` threads. The default 1 never starts numba's thread pool, which keeps it
        safe inside callers' own (forked) worker pools. Results equal :meth:`estimate` row by
        row.

        Raises:
            StateError: the arrays do not have matching leading sizes / widths.
        """
        Q = np.asarray(qs, dtype=float)
        V = np.asarray(vs, dtype=float)
        model, data = self.robot.model, self.data
        if Q.ndim != 2 or V.ndim != 2 or Q.shape[1] != model.nq or V.shape[1] != model.nv:
            raise StateError(
                f"expected qs (N, {model.nq}) and vs (N, {model.nv}); got {Q.shape} and {V.shape}"
            )
        N = Q.shape[0]
        if V.shape[0] != N:
            raise StateError(f"qs has {N} rows but vs has {V.shape[0]}")
        C = np.ones((N, 2), dtype=bool) if contacts is None else np.asarray(contacts, dtype=bool)
        if C.shape != (N, 2):
            raise StateError(f"contacts must be (N, 2) = ({N}, 2); got {C.shape}")
        P = np.zeros((N, 3)) if cops is None else np.asarray(cops, dtype=float)
        if P.shape != (N, 3):
            raise StateError(f"cops must be (N, 3) = ({N}, 3); got {P.shape}")
        with np.errstate(over="ignore", invalid="ignore"):  # the test of estimate(), per row
            norms = np.einsum("ij,ij->i", Q, Q) + np.einsum("ij,ij->i", V, V)
            ok = np.isfinite(norms + np.einsum("ij,ij->i", P, P))
        com = np.zeros((N, 3))
        hg = np.zeros((N, 6))
        seen = np.zeros((N, 6))
        locked: list[int] = []
        inertia = np.tile(np.eye(3), (N, 1, 1))
        m_l = np.tile(np.eye(4), (N, 1, 1))
        m_r = np.tile(np.eye(4), (N, 1, 1))
        mass = float(pin.computeTotalMass(model))
        oMi = data.oMi
        for i in np.flatnonzero(ok).tolist():
            pin.ccrba(model, data, Q[i], V[i])
            com[i] = data.com[0]
            h = data.hg.vector
            hg[i] = seen[i] = h
            h_seen = self._seen_momentum(h, V[i], bool(C[i, 0]), bool(C[i, 1]))
            if h_seen is not h:  # the same test as in estimate()
                seen[i] = h_seen
                locked.append(i)
            inertia[i] = data.Ig.inertia
            m_l[i] = oMi[self._jl].homogeneous
            m_r[i] = oMi[self._jr].homogeneous
        pts = np.empty((N, 6, 6))
        extra = np.empty((N, _N_EXTRA))
        quats = np.ascontiguousarray(Q[:, 3:7])
        args = (
            mass, com, seen, inertia, m_l, m_r, np.ascontiguousarray(C), P, cops is not None,
            quats, *self._args, pts, extra,
        )  # fmt: skip
        threads = max(1, min(int(workers), os.cpu_count() or 1))
        if threads == 1:
            _batch_core_serial(*args)
        else:
            previous = numba.get_num_threads()
            numba.set_num_threads(threads)
            try:
                _batch_core_parallel(*args)
            finally:
                numba.set_num_threads(previous)
        for i in locked:
            _report_whole_robot(extra[i], mass, hg[i], inertia[i])
        extra[~ok] = 0.0  # as estimate() reports an invalid state
        status = pts[:, :, 5].astype(np.uint8)
        status[~ok] = int(Status.INVALID_INPUT)
        valid = (pts[:, :, 3] != 0.0) & ok[:, None]
        step = (pts[:, :, 4] != 0.0) & ok[:, None]
        points = pts[:, :, 0:3].copy()
        points[~ok] = 0.0
        stance = (C[:, 0].astype(np.uint8) + 2 * C[:, 1].astype(np.uint8)) * ok
        k_c = hg[:, 3:6]
        return BatchEstimate(
            points, valid, step, status, com, extra[:, 0:3].copy(), k_c.copy(),
            extra[:, 6:9].copy(), extra[:, 13:16].copy(), stance.astype(np.uint8),
            extra[:, 16].copy(), extra[:, 17].copy(), extra[:, 18].copy(),
        )  # fmt: skip


_NO_COP = np.zeros(3)


def _velocity_indices(model: pin.Model, joints: set[int]) -> NDArray[np.int64]:
    """The velocity indices (into v) of the given joint ids, ascending."""
    idx = [
        model.joints[j].idx_v + k
        for j in sorted(joints)
        if j > 0
        for k in range(model.joints[j].nv)
    ]
    return np.array(idx, dtype=np.int64)


def _report_whole_robot(
    extra: FloatArray, mass: float, hg: FloatArray, inertia: FloatArray
) -> None:
    """Write the whole robot's v_C and ω_C into ``extra`` (the kernel saw a locked-leg h_G)."""
    vcom, _, omega_c = centroidal_core(mass, hg, inertia)
    extra[0:3] = vcom
    extra[3:6] = omega_c


def _result(
    pts: FloatArray,
    extra: FloatArray,
    com: FloatArray,
    k_c: FloatArray,
    poly: FloatArray,
    stance: Stance,
    t0: float,
) -> BalanceEstimateResult:
    rows = pts.tolist()
    bp = [
        BalancePoint(name, pts[e, 0:3], r[3] != 0.0, r[4] != 0.0, _STATUS[int(r[5])])
        for e, (name, r) in enumerate(zip(ESTIMATORS, rows, strict=True))
    ]
    return BalanceEstimateResult(
        com, extra[0:3], k_c, extra[3:6], extra[6:9], extra[9:12], bool(extra[12]), poly,
        stance, extra[13:16], bp[0], bp[1], bp[2], bp[3], bp[4], bp[5], float(extra[16]),
        float(extra[17]), float(extra[18]), time.perf_counter() - t0,
    )  # fmt: skip


# -- configuration -----------------------------------------------------------------------------
def _get(params: Mapping[str, Any], dotted: str, default: Any) -> Any:
    """Nested or flattened ("a.b") parameter lookup."""
    if dotted in params:
        return params[dotted]
    cur: Any = params
    for part in dotted.split("."):
        if not isinstance(cur, Mapping) or part not in cur:
            return default
        cur = cur[part]
    return cur


def _sole(value: Any, what: str) -> FloatArray | None:
    if value is None or (hasattr(value, "__len__") and len(value) == 0):
        return None
    a = np.asarray(value, dtype=float)
    if a.ndim == 1 and a.size % 3 == 0:  # ROS parameters are flat double arrays
        a = a.reshape(-1, 3)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1:
        raise ConfigError(f"{what} must be a flat list of x, y, z triples (m); got shape {a.shape}")
    return a


_DEFAULTS = EstimatorConfig()  # a key missing from the parameters: the library's default


def parse_swing_leg(spec: str) -> tuple[SwingLegModel, dict[str, SwingLegModel]]:
    """``"<model>[,<estimator>=<model>...]"`` → (the model of every estimator not named,
    {estimator: its own model}); models from :data:`SWING_LEG_MODELS`, estimators from
    :data:`ESTIMATORS`. "" → ("moving", {}) (callers treat "" as "no second estimate").

    Raises:
        ConfigError: an unknown model or estimator, or a malformed part.
    """
    expected = (
        f'expected "<model>[,<estimator>=<model>...]" with models {list(SWING_LEG_MODELS)} '
        f"and estimators {list(ESTIMATORS)}"
    )
    parts = [part.strip() for part in spec.split(",")] if spec.strip() else []
    base: str = "moving"
    own: dict[str, SwingLegModel] = {}
    for i, part in enumerate(parts):
        name, sep, model = part.partition("=")
        if not part:
            raise ConfigError(f'swing-leg model "{spec}": an empty part; {expected}')
        if not sep:
            if i != 0:
                raise ConfigError(f'swing-leg model "{spec}": "{part}" must come first; {expected}')
            base = part
            if base not in SWING_LEG_MODELS:
                raise ConfigError(f'swing-leg model "{spec}": unknown model "{part}"; {expected}')
            continue
        name, model = name.strip(), model.strip()
        if name not in ESTIMATORS or model not in SWING_LEG_MODELS or name in own:
            raise ConfigError(f'swing-leg model "{spec}": bad part "{part}"; {expected}')
        own[name] = model
    return base, own  # type: ignore[return-value]


def swing_leg_arg(value: str) -> str:
    """``argparse`` type of a swing-leg option: `value` checked by :func:`parse_swing_leg`
    (its message as the command line's error)."""
    import argparse

    try:
        parse_swing_leg(value)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return value


class SwingLegMix:
    """A second estimate whose points come from suites that differ from `suite` only in
    their swing-leg model, one model per estimator (``models``: estimator → model;
    :meth:`BalanceEstimator.with_swing_leg`). Each model's suite evaluates only the
    estimators that use it; COM, momentum, support and anchor are the state's, shared."""

    def __init__(self, suite: BalanceEstimator, models: dict[str, SwingLegModel]):
        self.models = dict(models)
        self._parts: list[tuple[BalanceEstimator, tuple[str, ...]]] = []
        for model in dict.fromkeys(models.values()):
            names = tuple(n for n in ESTIMATORS if models[n] == model)
            enabled = frozenset(names) & suite.config.enabled
            if enabled:
                cfg = replace(suite.config, swing_leg=model, enabled=enabled)
                self._parts.append((BalanceEstimator(suite.robot, cfg), names))

    def reestimate(
        self,
        result: BalanceEstimateResult,
        q: ArrayLike,
        v: ArrayLike,
        contacts: Sequence[bool],
        cop: ArrayLike | None = None,
    ) -> BalanceEstimateResult:
        """:meth:`BalanceEstimator.reestimate` with each estimator's own model: `result`
        itself in double support and flight, else its points replaced estimator by estimator
        (the SFPE's energy, threshold and α with the SFPE)."""
        if bool(contacts[0]) == bool(contacts[1]):
            return result
        fields: dict[str, Any] = {}
        for part, names in self._parts:
            r = part.estimate(q, v, contacts, cop)
            for name in names:
                fields[name] = getattr(r, name)
            if "sfpe" in names:
                fields.update(
                    sfpe_energy=r.sfpe_energy, sfpe_threshold=r.sfpe_threshold,
                    sfpe_alpha=r.sfpe_alpha,
                )  # fmt: skip
        return result._replace(**fields)


def soles_apply(params: Mapping[str, Any]) -> bool:
    """Whether the parameters' ``feet.*.sole`` corners are the robot's: ``feet.sole_model``
    names the model they were measured on ("" = any); for another ``robot_model`` (a bundled
    name, or a description file of that stem) the soles come from the model's own sole
    geometry, so one parameter file serves ``model:=humanoid`` as well."""
    sole_model = str(_get(params, "feet.sole_model", ""))
    model = str(_get(params, "robot_model", ""))
    return not sole_model or not model or sole_model in (model, Path(model).stem)


def config_from_params(params: Mapping[str, Any]) -> EstimatorConfig:
    """EstimatorConfig from the ``ros__parameters`` mapping of config/estimator.yaml
    (nested dicts or flattened dotted names, as rclpy reports them).

    Raises:
        ConfigError: a value is out of range or malformed.
    """
    b = float(_get(params, "dcm.time_constant", 0.0))
    soles = soles_apply(params)
    ground_cfg = _get(params, "ground", {})
    if "ground.type" in params:
        ground_cfg = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("ground.")}
    try:
        return EstimatorConfig(
            enabled=frozenset(_get(params, "enabled_estimators", list(ESTIMATORS))),
            gravity=float(_get(params, "gravity", 9.81)),
            dcm_time_constant=b if b > 0.0 else None,
            fpe_plane_normal=tuple(float(x) for x in _get(params, "fpe.plane_normal", (0, 1, 0))),  # type: ignore[arg-type]
            fpe_plane_frame=str(_get(params, "fpe.plane_frame", _DEFAULTS.fpe_plane_frame)),
            phi_max=float(_get(params, "fpe.phi_max", DEFAULT_PHI_MAX)),
            alpha_max=float(_get(params, "sfpe.alpha_max", DEFAULT_ALPHA_MAX)),
            final_theta=float(_get(params, "sfpe.final_theta", 0.0)),
            final_omega=float(_get(params, "sfpe.final_omega", 0.0)),
            angular_momentum=str(_get(params, "sfpe.angular_momentum", _DEFAULTS.angular_momentum)),  # type: ignore[arg-type]
            swing_leg=str(_get(params, "momentum.swing_leg", "moving")),  # type: ignore[arg-type]
            ground=ground_from_config(ground_cfg),
            left_foot=FootConfig(
                str(_get(params, "feet.left.body", "left_foot")),
                _sole(_get(params, "feet.left.sole", None), "feet.left.sole") if soles else None,
            ),
            right_foot=FootConfig(
                str(_get(params, "feet.right.body", "right_foot")),
                _sole(_get(params, "feet.right.sole", None), "feet.right.sole") if soles else None,
            ),
            contact_min_normal_force=float(_get(params, "contact.min_normal_force", 5.0)),
        )
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"malformed estimator parameter: {exc}") from None


def estimator_from_yaml(path: str | Path, models_dir: str | Path | None = None) -> BalanceEstimator:
    """Build the suite from a ROS 2 parameter file (``estimator_node: ros__parameters:``).

    ``robot_model`` is a bundled model name (``<models_dir>/<name>.xml``, default
    sim_bridge/models next to the config directory) or an MJCF/URDF path (relative paths
    resolve against the repository root, the config directory's parent).

    Raises:
        ConfigError: the file lacks ``estimator_node: ros__parameters:`` or a value is bad.
        ModelError: the robot description cannot be loaded.
    """
    import yaml

    p = Path(path)
    doc = yaml.safe_load(p.read_text())
    try:
        params = doc["estimator_node"]["ros__parameters"]
    except (KeyError, TypeError):
        raise ConfigError(f"{p} must contain estimator_node: ros__parameters:") from None
    return BalanceEstimator(
        _robot_from_params(params, p.parent.parent, models_dir), config_from_params(params)
    )


def _robot_from_params(
    params: Mapping[str, Any], root: Path, models_dir: str | Path | None
) -> Robot:
    name = str(params.get("robot_model", "biped"))
    if name.endswith((".xml", ".urdf")):
        robot_path = Path(name) if Path(name).is_absolute() else root / name
    else:
        base = Path(models_dir) if models_dir else root / "sim_bridge" / "models"
        robot_path = base / f"{name}.xml"
    return load_robot(robot_path, root_body=str(params.get("root_body", "pelvis")))

"""All six balance points from one robot state (ICP, DCM, FPE, 3D FPE, GFPE, SFPE).

:class:`BalanceEstimator` owns a Pinocchio data object and the configuration; one call of
:meth:`BalanceEstimator.estimate` does one ``pin.ccrba`` (COM, centroidal momentum and inertia,
and the joint placements used for the soles), builds the support polygon of the feet in
contact, and evaluates every enabled estimator on the shared centroidal state. The result,
:class:`BalanceEstimateResult`, maps 1:1 onto ``balance_msgs/BalanceEstimate`` (field names
match; each point is a :class:`BalancePoint` like ``balance_msgs/BalancePoint``).

:meth:`BalanceEstimator.estimate_batch` evaluates arrays of states for offline analysis and
returns arrays (:class:`BatchEstimate`).
"""

from __future__ import annotations

import itertools
import math
import multiprocessing as mp
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.centroidal import CentroidalState
from balance_estimators.dcm import dcm
from balance_estimators.errors import ConfigError, StateError
from balance_estimators.fpe import DEFAULT_PHI_MAX, fpe
from balance_estimators.fpe3d import fpe3d
from balance_estimators.gfpe import gfpe
from balance_estimators.ground import FlatGround, GroundModel, ground_from_config
from balance_estimators.icp import icp
from balance_estimators.robot import Robot, load_robot
from balance_estimators.sfpe import DEFAULT_ALPHA_MAX, AngularMomentumModel, sfpe
from balance_estimators.status import Status
from balance_estimators.support_polygon import (
    Stance,
    sole_points_from_mjcf,
    stance_of,
    support_polygon,
)

__all__ = [
    "ESTIMATORS",
    "BalanceEstimateResult",
    "BalanceEstimator",
    "BalancePoint",
    "BatchEstimate",
    "EstimatorConfig",
    "FootConfig",
    "config_from_params",
    "estimator_from_yaml",
]

FloatArray = NDArray[np.float64]
ESTIMATORS = ("icp", "dcm", "fpe", "fpe3d", "gfpe", "sfpe")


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
    ground: GroundModel = field(default_factory=FlatGround)
    left_foot: FootConfig = FootConfig("left_foot")
    right_foot: FootConfig = FootConfig("right_foot")
    contact_min_normal_force: float = 5.0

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


def _disabled(name: str, at: FloatArray) -> BalancePoint:
    return BalancePoint(name, at.copy(), False, False, Status.DISABLED)


def _inv3(a: FloatArray) -> list[list[float]]:
    """Inverse of a symmetric positive-definite 3×3 (adjugate; pure Python is fastest here)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    c00 = a11 * a22 - a12 * a21
    c01 = a02 * a21 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a10 * c01 + a20 * c02
    if det == 0.0:
        return [[0.0] * 3 for _ in range(3)]
    inv = 1.0 / det
    return [
        [c00 * inv, c01 * inv, c02 * inv],
        [
            (a12 * a20 - a10 * a22) * inv,
            (a00 * a22 - a02 * a20) * inv,
            (a02 * a10 - a00 * a12) * inv,
        ],
        [
            (a10 * a21 - a11 * a20) * inv,
            (a01 * a20 - a00 * a21) * inv,
            (a00 * a11 - a01 * a10) * inv,
        ],
    ]


class BalanceEstimator:
    """The estimator suite for one robot: ``estimate`` (one state) and ``estimate_batch``.

    Args:
        robot: the loaded robot (free-flyer model).
        config: suite parameters.

    Raises:
        ConfigError: a foot body is missing or has no sole geometry.
    """

    def __init__(self, robot: Robot, config: EstimatorConfig | None = None) -> None:
        self.robot = robot
        self.config = config or EstimatorConfig()
        self.data = robot.create_data()
        self._feet: list[tuple[int, list[list[float]]]] = []
        for foot in (self.config.left_foot, self.config.right_foot):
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
            self._feet.append((int(frame.parentJoint), local.tolist()))
        self._root_joint = 1

    def contacts_from_forces(self, left_fz: float, right_fz: float) -> tuple[bool, bool]:
        """Contact flags from the feet's normal forces (N) and ``contact_min_normal_force``."""
        f = self.config.contact_min_normal_force
        return (left_fz > f, right_fz > f)

    # -- one state ---------------------------------------------------------------------------
    def _centroidal(self, q: FloatArray, v: FloatArray) -> CentroidalState:
        model, data = self.robot.model, self.data
        pin.ccrba(model, data, q, v)
        ig = data.Ig
        mass = float(ig.mass)
        inertia = ig.inertia
        lx, ly, lz, kx, ky, kz = data.hg.vector.tolist()
        inv = _inv3(inertia)
        w = [inv[i][0] * kx + inv[i][1] * ky + inv[i][2] * kz for i in range(3)]
        return CentroidalState(
            mass,
            np.array(data.com[0]),
            np.array([lx / mass, ly / mass, lz / mass]),
            np.array([kx, ky, kz]),
            inertia,
            np.array(w),
        )

    def _soles(self, contacts: Sequence[bool]) -> list[list[list[float]]]:
        out = []
        for (jid, local), on in zip(self._feet, contacts, strict=True):
            if on:
                (r0, r1, r2, t0), (r3, r4, r5, t1), (r6, r7, r8, t2), _ = self.data.oMi[
                    jid
                ].homogeneous.tolist()
                out.append(
                    [
                        [
                            r0 * x + r1 * y + r2 * z + t0,
                            r3 * x + r4 * y + r5 * z + t1,
                            r6 * x + r7 * y + r8 * z + t2,
                        ]
                        for x, y, z in local
                    ]
                )
        return out

    def _fpe_normal(self, q: FloatArray) -> tuple[float, float, float]:
        n = self.config.fpe_plane_normal
        if self.config.fpe_plane_frame == "world":
            return n
        x, y, z, w = (float(c) for c in q[3:7])
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        c, s = math.cos(yaw), math.sin(yaw)
        return (c * n[0] - s * n[1], s * n[0] + c * n[1], 0.0)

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
            cop: measured COP (3,) in m, or None (then the SP centroid stands in, cop_valid False).

        Invalid input (wrong sizes, NaN/inf) gives every point Status.INVALID_INPUT; it never
        raises and never returns NaN.
        """
        t0 = time.perf_counter()
        qa = np.asarray(q, dtype=float)
        va = np.asarray(v, dtype=float)
        model = self.robot.model
        # one dot product per vector flags NaN/inf (and absurd magnitudes > 1e150) cheaply
        if (
            qa.shape != (model.nq,)
            or va.shape != (model.nv,)
            or not math.isfinite(float(qa @ qa) + float(va @ va))
            or len(contacts) != 2
            or (cop is not None and not np.isfinite(np.asarray(cop, dtype=float)).all())
        ):
            return self._invalid(t0)
        state = self._centroidal(qa, va)
        return self.estimate_from_state(state, self._soles(contacts), contacts, cop, qa, t0)

    def estimate_from_state(
        self,
        state: CentroidalState,
        soles_world: Sequence[Any],
        contacts: Sequence[bool],
        cop: ArrayLike | None = None,
        q: FloatArray | None = None,
        t0: float | None = None,
    ) -> BalanceEstimateResult:
        """All balance points from a centroidal state and world sole corners (no Pinocchio)."""
        t0 = time.perf_counter() if t0 is None else t0
        cfg = self.config
        g = cfg.gravity
        ground = cfg.ground
        en = cfg.enabled
        stance = stance_of(bool(contacts[0]), bool(contacts[1]))
        sp = support_polygon(soles_world, stance)
        cx, cy, _ = state.com.tolist()
        G = np.array([cx, cy, ground.height(cx, cy)])
        if cop is not None:
            cop_a = np.asarray(cop, dtype=float)
            cop_valid = True
        elif not sp.empty:
            cop_a = sp.centroid
            cop_valid = False
        else:
            cop_a = G.copy()
            cop_valid = False
        sup = None if sp.empty else sp
        pts: dict[str, BalancePoint] = {}
        if "icp" in en:
            r = icp(state, ground, g, sp)
            pts["icp"] = BalancePoint("icp", r.point, r.valid, r.step_needed, r.status)
        if "dcm" in en:
            d = dcm(state, ground, cfg.dcm_time_constant, g, sp)
            pts["dcm"] = BalancePoint("dcm", d.point, d.valid, d.step_needed, d.status)
        if "fpe" in en:
            n = self._fpe_normal(q) if q is not None else cfg.fpe_plane_normal
            f = fpe(state, ground, n, g, cfg.phi_max, sp)
            pts["fpe"] = BalancePoint("fpe", f.point, f.valid, f.step_needed, f.status)
        if "fpe3d" in en:
            f3 = fpe3d(state, ground, g, cfg.phi_max, sp)
            pts["fpe3d"] = BalancePoint("fpe3d", f3.point, f3.valid, f3.step_needed, f3.status)
        if "gfpe" in en:
            gf = gfpe(
                state,
                cop_a if (cop_valid or sup is not None) else None,
                sp,
                ground,
                g,
                cfg.alpha_max,
            )
            pts["gfpe"] = BalancePoint("gfpe", gf.point, gf.valid, gf.step_needed, gf.status)
        energy = threshold = alpha = 0.0
        anchor = G.copy()
        if "sfpe" in en:
            s = sfpe(
                state,
                sp,
                ground,
                cfg.dcm_time_constant,
                g,
                cfg.alpha_max,
                cfg.final_theta,
                cfg.final_omega,
                cfg.angular_momentum,
            )
            pts["sfpe"] = BalancePoint("sfpe", s.point, s.valid, s.step_needed, s.status)
            energy, threshold, alpha, anchor = s.energy, s.threshold, s.alpha, s.anchor
        for name in ESTIMATORS:
            if name not in pts:
                pts[name] = _disabled(name, G)
        return BalanceEstimateResult(
            state.com, state.com_velocity, state.angular_momentum,
            state.average_angular_velocity, G, cop_a, cop_valid, sp.vertices, stance, anchor,
            pts["icp"], pts["dcm"], pts["fpe"], pts["fpe3d"], pts["gfpe"], pts["sfpe"],
            float(energy), float(threshold), float(alpha), time.perf_counter() - t0,
        )  # fmt: skip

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

        With ``workers`` > 1 the rows are split over that many forked processes (default 1:
        serial, safe inside callers' own worker pools and ROS processes); each runs exactly
        :meth:`estimate`, so batch and per-state results are equal.

        Raises:
            StateError: the arrays do not have matching leading sizes / widths.
        """
        Q = np.asarray(qs, dtype=float)
        V = np.asarray(vs, dtype=float)
        model = self.robot.model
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
        P = None if cops is None else np.asarray(cops, dtype=float)
        if P is not None and P.shape != (N, 3):
            raise StateError(f"cops must be (N, 3) = ({N}, 3); got {P.shape}")
        n_workers = max(1, min(int(workers), N))
        if n_workers == 1 or "fork" not in mp.get_all_start_methods():
            return self._batch_rows(Q, V, C, P)
        global _FORKED_SUITE
        _FORKED_SUITE = self
        bounds = np.linspace(0, N, n_workers + 1).astype(int)
        jobs = [(int(a), int(b), Q[a:b], V[a:b], C[a:b], None if P is None else P[a:b])
                for a, b in itertools.pairwise(bounds.tolist())]  # fmt: skip
        try:
            with mp.get_context("fork").Pool(n_workers) as pool:
                parts = pool.map(_batch_job, jobs)
        finally:
            _FORKED_SUITE = None
        return BatchEstimate(*(np.concatenate(arrays) for arrays in zip(*parts, strict=True)))

    def _batch_rows(
        self, Q: FloatArray, V: FloatArray, C: NDArray[np.bool_], P: FloatArray | None
    ) -> BatchEstimate:
        out = _BatchBuffers(Q.shape[0])
        for i in range(Q.shape[0]):
            c = (bool(C[i, 0]), bool(C[i, 1]))
            out.put(i, self.estimate(Q[i], V[i], c, None if P is None else P[i]))
        return out.freeze()


_FORKED_SUITE: BalanceEstimator | None = None


def _batch_job(job: tuple[int, int, Any, Any, Any, Any]) -> tuple[Any, ...]:
    """Worker side of :meth:`BalanceEstimator.estimate_batch` (runs in a forked child)."""
    _, _, Q, V, C, P = job
    suite = _FORKED_SUITE
    if suite is None:  # pragma: no cover - only reachable without fork
        raise StateError("batch worker started without a suite")
    b = suite._batch_rows(Q, V, C, P)
    return tuple(getattr(b, f.name) for f in fields(b))


class _BatchBuffers:
    def __init__(self, n: int) -> None:
        self.points = np.zeros((n, 6, 3))
        self.valid = np.zeros((n, 6), dtype=bool)
        self.step = np.zeros((n, 6), dtype=bool)
        self.status = np.zeros((n, 6), dtype=np.uint8)
        self.vec = {
            k: np.zeros((n, 3))
            for k in ("com", "com_velocity", "angular_momentum", "cog", "anchor")
        }
        self.stance = np.zeros(n, dtype=np.uint8)
        self.scal = {k: np.zeros(n) for k in ("sfpe_energy", "sfpe_threshold", "sfpe_alpha")}

    def put(self, i: int, r: BalanceEstimateResult) -> None:
        for j, p in enumerate(r.points):
            self.points[i, j] = p.point
            self.valid[i, j] = p.valid
            self.step[i, j] = p.step_needed
            self.status[i, j] = int(p.status)
        for k, a in self.vec.items():
            a[i] = getattr(r, k)
        self.stance[i] = int(r.stance)
        for k, s in self.scal.items():
            s[i] = getattr(r, k)

    def freeze(self) -> BatchEstimate:
        return BatchEstimate(
            self.points, self.valid, self.step, self.status, self.vec["com"],
            self.vec["com_velocity"], self.vec["angular_momentum"], self.vec["cog"],
            self.vec["anchor"], self.stance, self.scal["sfpe_energy"],
            self.scal["sfpe_threshold"], self.scal["sfpe_alpha"],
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


def config_from_params(params: Mapping[str, Any]) -> EstimatorConfig:
    """EstimatorConfig from the ``ros__parameters`` mapping of config/estimator.yaml
    (nested dicts or flattened dotted names, as rclpy reports them).

    Raises:
        ConfigError: a value is out of range or malformed.
    """
    b = float(_get(params, "dcm.time_constant", 0.0))
    ground_cfg = _get(params, "ground", {})
    if "ground.type" in params:
        ground_cfg = {k.split(".", 1)[1]: v for k, v in params.items() if k.startswith("ground.")}
    try:
        return EstimatorConfig(
            enabled=frozenset(_get(params, "enabled_estimators", list(ESTIMATORS))),
            gravity=float(_get(params, "gravity", 9.81)),
            dcm_time_constant=b if b > 0.0 else None,
            fpe_plane_normal=tuple(float(x) for x in _get(params, "fpe.plane_normal", (0, 1, 0))),  # type: ignore[arg-type]
            fpe_plane_frame=str(_get(params, "fpe.plane_frame", "world")),
            phi_max=float(_get(params, "fpe.phi_max", DEFAULT_PHI_MAX)),
            alpha_max=float(_get(params, "sfpe.alpha_max", DEFAULT_ALPHA_MAX)),
            final_theta=float(_get(params, "sfpe.final_theta", 0.0)),
            final_omega=float(_get(params, "sfpe.final_omega", 0.0)),
            angular_momentum=str(_get(params, "sfpe.angular_momentum", "thesis")),  # type: ignore[arg-type]
            ground=ground_from_config(ground_cfg),
            left_foot=FootConfig(
                str(_get(params, "feet.left.body", "left_foot")),
                _sole(_get(params, "feet.left.sole", None), "feet.left.sole"),
            ),
            right_foot=FootConfig(
                str(_get(params, "feet.right.body", "right_foot")),
                _sole(_get(params, "feet.right.sole", None), "feet.right.sole"),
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

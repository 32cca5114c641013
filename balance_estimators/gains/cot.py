"""Cost-of-transport comparison objective of section 6.2.4, eqs. (6.3)–(6.4).

Reading of the thesis's "hybrid dynamics" (Featherstone's HD in spatial_v2): along each
nominal step (6.3) the *actuated* joints follow the quintic-spline trajectory
(:mod:`balance_estimators.gains.step`; acceleration-controlled), while the *passive*
contact joint is torque-controlled with ``τp = 0`` and moves as the dynamics dictate:

``Hpp q̈p = −(Hpa q̈a + bp)``,   ``τa = Hap q̈p + Haa q̈a + ba``   (b = C q̇ + g)

The passive angle starts at ``qp(0) = −θp``; its initial rate ``q̇p(0)`` is found by
shooting (secant method) so that the step ends at ``qp(T) = +θp`` as (6.3) prescribes —
this is what makes the trajectory "dynamically feasible". Integration is RK4 with the
actuated motion evaluated analytically at every stage; ``b`` and ``H`` come from
``pin.nonLinearEffects`` and ``pin.crba`` on the contact-rooted planar model (gravity −y).

The energy is the signed actuator work ``W = ∫ τa·q̇a dt`` (flat ground, no impact, no
absolute power), the step length ``d`` the distance between the feet at the start (and,
by symmetry, the end) of the step, ``d = 2 ll sin θp``, and

``CoT = W / (m g d)``,   ``J_CoT(x) = −(1/nψ) Σ_ψ CoT_ψ``   (6.4)

Because the passive joint does no work, ``W`` equals the change of total mechanical
energy over the step (tested); a step that cannot reach ``qp(T) = θp`` gets ``CoT = inf``
and ``reached = False`` instead of an exception.

``mode="pointwise"`` is the other reading: HD evaluated along the spline itself (passive
angle from the spline too, ``τp = 0`` imposed at every sample, the resulting ``q̈p``
discarded), no integration -- cheaper, but not a dynamically consistent motion.

Observation (not a test): with the other parameters at the Go optimum of Table 6.6, both
readings (and absolute or positive-only power) give a *lower* CoT for the heavier body,
mb/m = 3/4 (J_CoT = −0.0043 integrated, −0.0046 pointwise) than for the thesis's CoT
optimum mb/m = 1/2 (−0.0097, −0.0096), so the CoT column of Table 6.6 is not reproduced
with these rest-to-rest quintic steps (T = 1 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains.families import Biped5Planar, Family
from balance_estimators.gains.mechanism import build_mechanism, full_crba
from balance_estimators.gains.poses import check_poses, uniform_grid
from balance_estimators.gains.step import STEP_LOWER, STEP_UPPER, step_trajectory

__all__ = [
    "CotObjective",
    "CotResult",
    "StepDynamics",
    "cost_of_transport",
    "default_steps",
    "pointwise_work",
    "shoot_step",
    "simulate_step",
]

FloatArray = NDArray[np.float64]
GRAVITY = 9.81


@dataclass(frozen=True, eq=False)
class StepDynamics:
    """One integrated step: times, passive angle/rate, actuator torques and energies.

    Attributes:
        t: (T,) times (s).
        qp: (T,) passive angle (rad).
        qp_dot: (T,) passive rate (rad/s).
        tau: (T, 4) actuator torques (N·m), tree joint order.
        power: (T,) actuator power τa·q̇a (W).
        energy: (T,) total mechanical energy (J).
        work: ∫ τa·q̇a dt (J), trapezoidal rule on the RK4 grid.
    """

    t: FloatArray
    qp: FloatArray
    qp_dot: FloatArray
    tau: FloatArray
    power: FloatArray
    energy: FloatArray
    work: float


@dataclass(frozen=True, eq=False)
class CotResult:
    """Cost of transport of one design over a set of steps.

    Attributes:
        objective: ``J_CoT`` of eq. (6.4) (to be maximized; −mean CoT), −inf if any step
            failed to reach its end pose.
        cot: (M,) W/(m g d) per step.
        work: (M,) actuator work (J).
        distance: (M,) step length d (m).
        qp_dot0: (M,) shooting solution q̇p(0) (rad/s).
        reached: (M,) whether qp(T) = θp was reached.
    """

    objective: float
    cot: FloatArray
    work: FloatArray
    distance: FloatArray
    qp_dot0: FloatArray
    reached: NDArray[np.bool_]


def default_steps(n: int = 3) -> FloatArray:
    """An n³ grid of step parameters (θp, θk, θb) within the section 6.2.4 ranges."""
    return uniform_grid(STEP_LOWER, STEP_UPPER, n)


class _Model:
    def __init__(self, family: Biped5Planar, x: FloatArray) -> None:
        self.family = family
        self.mech = build_mechanism(family.tree(x), virtual=False)
        self.model = self.mech.model
        self.data = self.model.createData()
        self.sign = np.array([0.0, -1.0, -1.0, 1.0])  # pose [qp qb ql qk] -> tree [.. ]

    def actuated(self, step: FloatArray, t: FloatArray, duration: float) -> tuple[FloatArray, ...]:
        tr = step_trajectory(step[None, :], t, duration)
        # tree actuated joints: [stance knee (0), −qb, −ql, qk]
        conv = np.array([[0, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1.0]])
        return tr.q[0] @ conv.T, tr.qd[0] @ conv.T, tr.qdd[0] @ conv.T

    def passive_acc(
        self, qp: float, vp: float, qa: FloatArray, va: FloatArray, aa: FloatArray
    ) -> tuple[float, FloatArray, FloatArray, FloatArray]:
        q = np.concatenate([[qp], qa])
        v = np.concatenate([[vp], va])
        H = full_crba(self.model, self.data, q)
        b = np.array(pin.nonLinearEffects(self.model, self.data, q, v))
        ap = -(H[0, 1:] @ aa + b[0]) / H[0, 0]
        tau = H[1:, 0] * ap + H[1:, 1:] @ aa + b[1:]
        return float(ap), tau, H, q

    def energy(self, q: FloatArray, v: FloatArray, H: FloatArray) -> float:
        pin.centerOfMass(self.model, self.data, q)
        mass = float(pin.computeTotalMass(self.model))
        return 0.5 * float(v @ H @ v) + mass * GRAVITY * float(self.data.com[0][1])


def simulate_step(
    family: Biped5Planar,
    x: FloatArray,
    step: FloatArray,
    qp_dot0: float,
    duration: float = 1.0,
    n_steps: int = 100,
) -> StepDynamics:
    """Integrate the hybrid dynamics of one step (passive τ = 0, actuated prescribed)."""
    mdl = _Model(family, x)
    h = duration / n_steps
    t = np.linspace(0.0, duration, n_steps + 1)
    t_half = t[:-1] + 0.5 * h
    qa, va, aa = mdl.actuated(step, t, duration)
    qa_h, va_h, aa_h = mdl.actuated(step, t_half, duration)
    qp = np.empty(n_steps + 1)
    vp = np.empty(n_steps + 1)
    qp[0], vp[0] = -step[0], qp_dot0
    for i in range(n_steps):

        def f(y: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
            return np.array([y[1], mdl.passive_acc(y[0], y[1], a, b, c)[0]])

        y = np.array([qp[i], vp[i]])
        k1 = f(y, qa[i], va[i], aa[i])
        k2 = f(y + 0.5 * h * k1, qa_h[i], va_h[i], aa_h[i])
        k3 = f(y + 0.5 * h * k2, qa_h[i], va_h[i], aa_h[i])
        k4 = f(y + h * k3, qa[i + 1], va[i + 1], aa[i + 1])
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        qp[i + 1], vp[i + 1] = y
    tau = np.empty((n_steps + 1, 4))
    energy = np.empty(n_steps + 1)
    for i in range(n_steps + 1):
        _, tau[i], H, q = mdl.passive_acc(qp[i], vp[i], qa[i], va[i], aa[i])
        energy[i] = mdl.energy(q, np.concatenate([[vp[i]], va[i]]), H)
    power = np.einsum("ti,ti->t", tau, va)
    work = float(np.trapezoid(power, t))
    return StepDynamics(t=t, qp=qp, qp_dot=vp, tau=tau, power=power, energy=energy, work=work)


def shoot_step(
    family: Biped5Planar, x: FloatArray, step: FloatArray, duration: float = 1.0,
    n_steps: int = 100, tol: float = 1e-9, max_iter: int = 20,
) -> tuple[StepDynamics, bool]:  # fmt: skip
    """Find q̇p(0) with qp(T) = θp by the secant method; returns the step and success."""
    target = step[0]
    v0, v1 = 2 * step[0] / duration, 3 * step[0] / duration
    s0 = simulate_step(family, x, step, v0, duration, n_steps)
    s1 = simulate_step(family, x, step, v1, duration, n_steps)
    f0, f1 = s0.qp[-1] - target, s1.qp[-1] - target
    for _ in range(max_iter):
        if abs(f1) < tol:
            return s1, True
        if f1 == f0 or not np.isfinite(f1):
            break
        v2 = v1 - f1 * (v1 - v0) / (f1 - f0)
        v0, f0 = v1, f1
        v1 = float(np.clip(v2, -20.0, 20.0))
        s1 = simulate_step(family, x, step, v1, duration, n_steps)
        f1 = s1.qp[-1] - target
    return s1, bool(abs(f1) < 1e-6)


def pointwise_work(
    family: Biped5Planar, x: FloatArray, step: FloatArray, duration: float = 1.0,
    n_steps: int = 100,
) -> float:  # fmt: skip
    """``∫ τa·q̇a dt`` with HD evaluated pointwise along the spline (``mode="pointwise"``)."""
    mdl = _Model(family, x)
    t = np.linspace(0.0, duration, n_steps + 1)
    qa, va, aa = mdl.actuated(step, t, duration)
    tr = step_trajectory(step[None, :], t, duration)
    power = np.empty(t.size)
    for i in range(t.size):
        _, tau, _, _ = mdl.passive_acc(tr.q[0, i, 0], tr.qd[0, i, 0], qa[i], va[i], aa[i])
        power[i] = tau @ va[i]
    return float(np.trapezoid(power, t))


def cost_of_transport(
    x: ArrayLike | None = None,
    steps: ArrayLike | None = None,
    duration: float = 1.0,
    n_steps: int = 100,
    family: Biped5Planar | None = None,
    mode: Literal["integrated", "pointwise"] = "integrated",
) -> CotResult:
    """``J_CoT`` (6.4) of a 2D 5-link biped design over steps (θp, θk, θb) (6.3).

    Args:
        x: the design (Table 6.5 ratios; None: nominal).
        steps: (M, 3) step parameters (None: :func:`default_steps`).
        duration: step duration T (s).
        n_steps: RK4 steps per step.
        family: the 2D 5-link family (its m = 50 kg, l = 2 m).
        mode: ``integrated`` (passive joint integrated, shooting) or ``pointwise``.
    """
    fam = family or Biped5Planar()
    X = fam.repair(fam.check_parameters(x))
    S = default_steps() if steps is None else check_poses(steps, 3, "biped5_2d steps")
    if duration <= 0 or n_steps < 4:
        raise GainError("duration: expected T > 0 and at least 4 integration steps")
    if mode not in ("integrated", "pointwise"):
        raise GainError(f'mode "{mode}" is unknown; expected integrated or pointwise')
    g = fam.geometry(X)
    ll = g.lt + g.ls
    m = fam.mass
    cot = np.empty(S.shape[0])
    work = np.empty(S.shape[0])
    dist = 2.0 * ll * np.sin(S[:, 0])
    v0 = np.empty(S.shape[0])
    reached = np.zeros(S.shape[0], dtype=bool)
    for i, step in enumerate(S):
        if mode == "pointwise":
            ok, work[i], v0[i] = True, pointwise_work(fam, X, step, duration, n_steps), np.nan
        else:
            dyn, ok = shoot_step(fam, X, step, duration, n_steps)
            work[i], v0[i] = dyn.work, dyn.qp_dot[0]
        reached[i] = ok
        cot[i] = work[i] / (m * GRAVITY * dist[i]) if ok else np.inf
    objective = -float(np.mean(cot)) if np.all(reached) else -np.inf
    return CotResult(objective=objective, cot=cot, work=work, distance=dist, qp_dot0=v0,
                     reached=reached)  # fmt: skip


@dataclass(frozen=True, eq=False)
class CotObjective:
    """Picklable ``J_CoT(x)`` (6.4) for :func:`~balance_estimators.gains.optimizer.optimize`."""

    family: Family
    poses: FloatArray
    duration: float = 1.0
    n_steps: int = 60

    def __call__(self, x: FloatArray) -> float:
        if not isinstance(self.family, Biped5Planar):
            raise GainError('gain "CoT": only the biped5_2d family has a cost of transport')
        return cost_of_transport(x, self.poses, self.duration, self.n_steps, self.family).objective

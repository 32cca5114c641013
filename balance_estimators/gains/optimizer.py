"""Global design optimization ``max_x J(x) s.t. x_min ≤ x ≤ x_max`` (eq. 5.19).

One call, :func:`optimize`, is the API the ROS action node uses:

* methods: scipy ``differential_evolution`` (default) or CMA-ES (``cma``), then an optional
  bounded L-BFGS-B polish (which lands optima that sit on a bound exactly on it);
* every candidate evaluates all key poses in one batched computation; candidates of a
  generation are split into a few chunks evaluated in parallel through any
  ``concurrent.futures.Executor`` (a ``ProcessPoolExecutor`` by default, a Dask
  ``distributed.Client.get_executor()`` for large studies, :class:`SerialExecutor` inline);
* seeded and reproducible: the same seed gives the same result whatever the executor;
* progress: ``on_generation(GenerationReport)`` after every generation; returning True
  cancels, and the best-so-far design is returned with ``canceled=True``.

Parameters with equal bounds are fixed (section 5.4) and removed from the search space.
A candidate whose objective is not finite (a singular key pose, ``|c| = 0`` for Gω) is
ranked worst rather than best.
"""

from __future__ import annotations

import multiprocessing
import operator
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import differential_evolution, minimize
from scipy.stats import qmc

from balance_estimators.errors import GainError
from balance_estimators.gains.evaluate import WeightsLike, make_objective
from balance_estimators.gains.families import Family, get_family

__all__ = [
    "METHODS",
    "GenerationReport",
    "OptimizeResult",
    "SerialExecutor",
    "check_bounds",
    "check_seed",
    "cma_seed",
    "optimize",
]

FloatArray = NDArray[np.float64]
METHODS: tuple[str, ...] = ("differential_evolution", "cma")
_WORST = 1e300


@dataclass(frozen=True)
class GenerationReport:
    """Progress after one generation.

    Attributes:
        generation: 1-based generation number.
        best_objective: best J(x) found so far.
        best_parameters: the full design vector achieving it.
        evaluations: objective evaluations done so far.
    """

    generation: int
    best_objective: float
    best_parameters: FloatArray
    evaluations: int


@dataclass(frozen=True, eq=False)
class OptimizeResult:
    """Outcome of :func:`optimize`.

    Attributes:
        parameters: best design x (full vector, fixed parameters included).
        objective: J(x) at ``parameters`` (maximized).
        generations: generations run.
        evaluations: objective evaluations.
        canceled: True when ``on_generation`` asked to stop.
        success: True when the method converged (or stopped by its budget without error).
        message: the method's message.
        method: ``differential_evolution`` or ``cma``.
        seed: the seed used.
        history: one :class:`GenerationReport` per generation.
    """

    parameters: FloatArray
    objective: float
    generations: int
    evaluations: int
    canceled: bool
    success: bool
    message: str
    method: str
    seed: int
    history: tuple[GenerationReport, ...]


class SerialExecutor(Executor):
    """A ``concurrent.futures.Executor`` that runs every call inline (no processes)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        fut: Future[Any] = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # pragma: no cover - propagated to the caller
            fut.set_exception(exc)
        return fut


def _default_executor() -> Executor:
    """A ProcessPoolExecutor on a forkserver context: safe to create from a process that
    already runs threads (a ROS 2 node's executor), one worker per core."""
    ctx = multiprocessing.get_context("forkserver")
    return ProcessPoolExecutor(max_workers=os.cpu_count() or 2, mp_context=ctx)


def check_bounds(family: Family, bounds: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    """Validate bounds: (n, 2) pairs, or (lower, upper); None or empty: the family's defaults.

    The box must be physical and hold a feasible design (:meth:`Family.check_box`: e.g. no
    bound that makes a mass or a length ≤ 0; for ``ip3`` min m1/m + min m2/m ≤ 1 − ε).

    Raises:
        GainError: naming ``bounds`` (and the parameter) on shape errors, min > max, a bound
            outside the parameter's physical range or a box without a feasible design.
    """
    if bounds is None or np.asarray(bounds, dtype=np.float64).size == 0:
        return family.lower.copy(), family.upper.copy()
    B = np.asarray(bounds, dtype=np.float64)
    n = family.n_parameters
    if B.shape == (2, n) and B.shape != (n, 2):
        B = B.T
    if B.shape != (n, 2):
        raise GainError(
            f'bounds: family "{family.name}" expects {n} (min, max) pairs '
            f"({', '.join(family.parameter_names)}); got shape {B.shape}"
        )
    if not np.all(np.isfinite(B)):
        raise GainError("bounds: expected finite values")
    bad = np.flatnonzero(B[:, 0] > B[:, 1])
    if bad.size:
        i = int(bad[0])
        raise GainError(
            f"bounds: min > max for parameter {family.parameter_names[i]} "
            f"({B[i, 0]:g} > {B[i, 1]:g})"
        )
    lower, upper = B[:, 0].copy(), B[:, 1].copy()
    family.check_box(lower, upper)
    return lower, upper


def check_seed(seed: int) -> int:
    """Validate a random seed: a non-negative integer (any size; ``numpy.random`` seeds).

    Raises:
        GainError: naming ``seed`` when it is negative or not an integer.
    """
    try:
        value = operator.index(seed)
    except TypeError:
        raise GainError(f"seed: expected a non-negative integer, got {seed!r}") from None
    if value < 0:
        raise GainError(f"seed: expected a non-negative integer, got {value}")
    return int(value)


#: CMA-ES seeds numpy's legacy generator, which takes 1 … 2³² − 1 here (0 means "random").
_CMA_SEEDS = 2**32 - 1


def cma_seed(seed: int) -> int:
    """The seed handed to ``cma``: ``seed mod (2³² − 1) + 1`` -- deterministic, in cma's
    range, and ``seed + 1`` for every seed below 2³² − 1 (so seeds 0 and 2³² − 1 coincide)."""
    return int(seed) % _CMA_SEEDS + 1


class _Objective(Protocol):
    @property
    def family(self) -> Family: ...

    def __call__(self, x: FloatArray) -> float: ...


@dataclass(frozen=True, eq=False)
class _Reduced:
    """Objective on the free parameters, normalised to [0, 1], negated for minimization."""

    objective: _Objective
    lower: FloatArray
    upper: FloatArray
    free: NDArray[np.intp]

    def full(self, z: FloatArray) -> FloatArray:
        x = self.lower.copy()
        lo, hi = self.lower[self.free], self.upper[self.free]
        z = np.clip(z, 0.0, 1.0)
        # exact bound values at z = 0 and z = 1 (optima on bounds match them exactly)
        x[self.free] = np.where(z >= 1.0, hi, np.where(z <= 0.0, lo, lo + z * (hi - lo)))
        return self.objective.family.repair(x, self.lower, self.upper)

    def __call__(self, z: FloatArray) -> float:
        J = self.objective(self.full(np.asarray(z, dtype=np.float64)))
        return -J if np.isfinite(J) else _WORST


def _eval_chunk(func: Callable[[FloatArray], float], chunk: list[FloatArray]) -> list[float]:
    return [float(func(z)) for z in chunk]


class _ChunkMap:
    """A ``map``-like that evaluates a generation in a few executor tasks."""

    def __init__(self, executor: Executor, chunks: int) -> None:
        self.executor = executor
        self.chunks = max(1, chunks)
        self.evaluations = 0

    def __call__(self, func: Callable[[FloatArray], float], items: Iterable[Any]) -> list[float]:
        batch = [np.asarray(z, dtype=np.float64) for z in items]
        self.evaluations += len(batch)
        k = min(self.chunks, len(batch))
        parts = [batch[i::k] for i in range(k)]  # interleaved: balanced chunks
        futures = [self.executor.submit(_eval_chunk, func, part) for part in parts]
        results = [f.result() for f in futures]
        out = [0.0] * len(batch)
        for i, res in enumerate(results):
            for j, value in enumerate(res):
                out[i + j * k] = value
        return out


_CANCELED = {False: "canceled by on_generation", True: "canceled by should_stop in the polish"}


class _StopRequestedError(Exception):
    """`should_stop` said stop, inside the polish."""


class _Stoppable:
    """The reduced objective for the polish: counts its evaluations, keeps the best one,
    and raises :class:`_StopRequestedError` before an evaluation once `should_stop()` is True."""

    def __init__(self, f: Callable[[FloatArray], float], should_stop: Callable[[], bool] | None):
        self.f, self.should_stop = f, should_stop
        self.calls = 0
        self.best_f, self.best_z = float("inf"), np.zeros(0)

    def __call__(self, z: FloatArray) -> float:
        if self.should_stop is not None and self.should_stop():
            raise _StopRequestedError
        self.calls += 1
        value = float(self.f(z))
        if value < self.best_f:
            self.best_f, self.best_z = value, np.array(z, dtype=float)
        return value


def optimize(
    family: str | Family,
    bounds: ArrayLike | None = None,
    poses: ArrayLike | None = None,
    gain: str = "Go",
    norm: str | int | float = "2",
    weights: WeightsLike = None,
    aggregate: str = "mean",
    method: str = "differential_evolution",
    seed: int = 0,
    max_generations: int = 100,
    population: int | None = None,
    executor: Executor | None = None,
    on_generation: Callable[[GenerationReport], bool | None] | None = None,
    *,
    polish: bool = True,
    tol: float = 1e-8,
    chunks: int | None = None,
    stall_generations: int | None = None,
    corner_seeding: bool | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> OptimizeResult:
    """Maximize the gain objective J(x) (eqs. 5.19–5.30) of ``family`` within ``bounds``.

    Args:
        family: family name or instance.
        bounds: (n, 2) (min, max) per parameter; None: the family's bounds. Equal bounds fix
            a parameter.
        poses: key poses Q (None: the family's default set).
        gain, norm, weights, aggregate: the objective, as in :func:`evaluate`; ``gain="CoT"``
            selects the cost-of-transport objective (6.4) of ``biped5_2d``, with ``poses``
            then the (M, 3) step parameters (θp, θk, θb) of eq. (6.3).
        method: ``differential_evolution`` (default) or ``cma``.
        seed: random seed, a non-negative integer; the same seed gives the same result
            (CMA-ES gets :func:`cma_seed` of it).
        max_generations: generation budget.
        population: candidates per generation (None or 0: 15 per free parameter for DE,
            the CMA-ES default otherwise); at least 5.
        executor: where to evaluate candidates (None: a forkserver ProcessPoolExecutor
            with ``os.cpu_count()`` workers, created and shut down here).
        on_generation: called after each generation; returning True cancels the run.
        polish: finish with a bounded L-BFGS-B from the best design, then snap coordinates
            within 0.1 % of a bound onto it when that does not worsen J.
        tol: convergence tolerance (relative spread of the DE population's objectives,
            CMA-ES ``tolfun``).
        chunks: executor tasks per generation (None: 2 × the executor's workers, at least 2).
        stall_generations: stop (converged, then polish) when the best objective has not
            improved by more than 1e-6 (relative) for this many generations.
        corner_seeding: DE only -- evaluate all 2ⁿ corners of the box (n free parameters)
            and put the best of them, min(population // 2, 2ⁿ), into the initial
            population (the rest stays Latin-hypercube); the gain
            optima of chapter 6 mostly sit on bounds, and corners are where DE's
            random re-sampling of out-of-bound trials rarely lands. None: on for n ≤ 10
            (gain objectives; off for the CoT).
        should_stop: asked before every evaluation of the polish (which has no
            generations for ``on_generation`` to stop); True ends it at once with the
            design found so far and ``canceled=True`` (the ROS node's cancel request).
    """
    obj: _Objective
    if gain.lower() == "cot":
        from balance_estimators.gains.cot import CotObjective, default_steps
        from balance_estimators.gains.poses import check_poses

        fam = get_family(family)
        steps = default_steps() if poses is None else check_poses(poses, 3, "biped5_2d steps")
        obj = CotObjective(fam, steps)
    else:
        obj = make_objective(family, poses, gain, norm, weights, aggregate)
    fam = obj.family
    lower, upper = check_bounds(fam, bounds)
    seed = check_seed(seed)
    if method not in METHODS:
        raise GainError(f'method "{method}" is unknown; expected one of {", ".join(METHODS)}')
    if max_generations < 1:
        raise GainError("max_generations: expected a positive generation budget")
    free = np.flatnonzero(upper > lower)
    red = _Reduced(obj, lower, upper, free)
    if free.size == 0:
        x = red.full(np.zeros(0))
        return OptimizeResult(x, obj(x), 0, 1, False, True, "all parameters fixed", method,
                              seed, ())  # fmt: skip
    n = int(free.size)
    pop = int(population) if population else (15 * n if method != "cma" else 0)
    if method != "cma" and pop < 5:
        raise GainError("population: differential evolution needs at least 5 candidates")
    own = executor is None
    ex: Executor = _default_executor() if own else executor  # type: ignore[assignment]
    workers = getattr(ex, "_max_workers", None) or 2
    mapper = _ChunkMap(ex, chunks if chunks is not None else max(2, 2 * int(workers)))
    history: list[GenerationReport] = []
    state = {"canceled": False, "stalled": False, "in_polish": False}

    def report(z_best: FloatArray, f_best: float) -> bool:
        x_best = red.full(np.asarray(z_best))
        rep = GenerationReport(len(history) + 1, -float(f_best), x_best, mapper.evaluations)
        history.append(rep)
        if on_generation is not None and on_generation(rep):
            state["canceled"] = True
            return True
        if stall_generations and len(history) > stall_generations:
            old = history[-1 - stall_generations].best_objective
            if rep.best_objective - old <= 1e-6 * max(1.0, abs(old)):
                state["stalled"] = True
                return True
        return False

    try:
        if method == "cma":
            z, f, success, message = _run_cma(red, n, pop, seed, max_generations, tol, mapper,
                                              report)  # fmt: skip
        else:
            is_cot = gain.lower() == "cot"  # each CoT evaluation integrates steps: no seeding
            seeding = corner_seeding if corner_seeding is not None else (n <= 10 and not is_cot)
            z, f, success, message = _run_de(red, n, pop, seed, max_generations, tol, mapper,
                                             report, seeding)  # fmt: skip
        evaluations = mapper.evaluations
        if polish and not state["canceled"]:
            polished = _Stoppable(red, should_stop)
            try:
                res = minimize(polished, z, method="L-BFGS-B", bounds=[(0.0, 1.0)] * n)
                if res.fun <= f:
                    z, f = np.asarray(res.x), float(res.fun)
                z, f = _snap_to_bounds(polished, z, f)
            except _StopRequestedError:
                state["canceled"] = state["in_polish"] = True
                if polished.best_f <= f:
                    z, f = polished.best_z, polished.best_f
            evaluations += polished.calls
    finally:
        if own:
            ex.shutdown(wait=True)
    x = red.full(np.asarray(z))
    return OptimizeResult(
        parameters=x,
        objective=-f if f < _WORST else float("inf"),
        generations=len(history),
        evaluations=evaluations,
        canceled=state["canceled"],
        success=bool(success) or state["canceled"] or state["stalled"],
        message=_CANCELED[state["in_polish"]]
        if state["canceled"]
        else (
            f"no improvement in {stall_generations} generations" if state["stalled"] else message
        ),
        method=method,
        seed=seed,
        history=tuple(history),
    )


def _snap_to_bounds(
    red: Callable[[FloatArray], float], z: FloatArray, f: float, tol: float = 1e-3
) -> tuple[FloatArray, float]:
    """Put coordinates within ``tol`` (of the range) of a bound exactly on it, all at once
    and then one by one, keeping every snap that does not worsen the objective."""
    z = np.asarray(z, dtype=np.float64).copy()
    near = np.where(z < tol, 0.0, np.where(z > 1.0 - tol, 1.0, z))
    idx = np.flatnonzero(near != z)
    if idx.size == 0:
        return z, f
    slack = 1e-12 * max(1.0, abs(f))
    f_all = red(near)
    if f_all <= f + slack:
        return near, f_all
    for i in idx:
        trial = z.copy()
        trial[i] = near[i]
        f_i = red(trial)
        if f_i <= f + slack:
            z, f = trial, f_i
    return z, f


def _best_corners(red: _Reduced, n: int, k: int, mapper: _ChunkMap) -> FloatArray:
    """The ``k`` best of the ``2ⁿ`` corners of the (normalised) parameter box."""
    corners = ((np.arange(2**n)[:, None] >> np.arange(n)[None, :]) & 1).astype(np.float64)
    values = np.asarray(mapper(red, list(corners)))
    order = np.argsort(values, kind="stable")
    return np.asarray(corners[order[:k]])


def _run_de(
    red: _Reduced,
    n: int,
    pop: int,
    seed: int,
    max_generations: int,
    tol: float,
    mapper: _ChunkMap,
    report: Callable[[FloatArray, float], bool],
    corner_seeding: bool = False,
) -> tuple[FloatArray, float, bool, str]:
    rng = np.random.default_rng(seed)
    init = qmc.LatinHypercube(d=n, rng=rng).random(pop)
    if corner_seeding:
        k = min(pop // 2, 2**n)  # a small box has fewer corners than half a population
        init[:k] = _best_corners(red, n, k, mapper)

    def callback(intermediate_result: Any) -> bool:
        return report(np.asarray(intermediate_result.x), float(intermediate_result.fun))

    res = differential_evolution(
        red,
        [(0.0, 1.0)] * n,
        maxiter=max_generations,
        init=init,
        rng=rng,
        tol=tol,
        polish=False,
        updating="deferred",
        workers=mapper,
        callback=callback,
    )
    return np.asarray(res.x), float(res.fun), bool(res.success), str(res.message)


def _run_cma(
    red: _Reduced,
    n: int,
    pop: int,
    seed: int,
    max_generations: int,
    tol: float,
    mapper: _ChunkMap,
    report: Callable[[FloatArray, float], bool],
) -> tuple[FloatArray, float, bool, str]:
    try:
        import cma
    except ImportError:  # pragma: no cover - cma is pinned in requirements.txt
        raise GainError('method "cma" needs the cma package (pip install cma)') from None
    rng = np.random.default_rng(seed)
    opts: dict[str, Any] = {
        "bounds": [0.0, 1.0],
        "seed": cma_seed(seed),
        "maxiter": max_generations,
        "verbose": -9,
        "tolfun": tol,
    }
    if pop:
        opts["popsize"] = pop
    es = cma.CMAEvolutionStrategy(rng.uniform(0.25, 0.75, n), 0.3, opts)
    best_z, best_f = np.full(n, 0.5), np.inf
    while not es.stop():
        Z = es.ask()
        F = mapper(red, Z)
        es.tell(Z, F)
        i = int(np.argmin(F))
        if F[i] < best_f:
            best_z, best_f = np.clip(np.asarray(Z[i]), 0, 1), float(F[i])
        if report(best_z, best_f):
            break
    stop = es.stop()
    return best_z, best_f, True, ", ".join(f"{k}={v}" for k, v in stop.items()) or "stopped"

"""ROS 2 node ``gain_optimizer_node``: generalized gains service and design optimization action.

A thin adapter (STYLE.md §1) over :mod:`balance_estimators.gains` (thesis chapter 5):

``~/evaluate_gains`` (balance_msgs/srv/EvaluateGains)
    :func:`~balance_estimators.gains.evaluate.evaluate` of one design at key poses.
    ``poses`` is row-major ``n_poses × pose_dim`` (``pose_dim`` 0: the family's dimension),
    ``output_weights``/``input_weights`` are row-major square matrices W_G, W_a of eq. (5.30)
    (empty: identity). The response carries J(x) (eq. 5.20), J_W(q, x) per pose (5.30) and
    the gain matrices G_a (5.18) row-major ``n_poses × rows × cols``.

    **Singular poses** (``|c| = 0`` for Gω) are not errors: the library's ``inf`` is passed
    through unchanged -- that pose's ``per_pose`` entry and all its ``rows × cols`` ``gains``
    entries are ``+inf`` (IEEE 754 infinity, carried as is by the float64 fields), the
    ``objective`` is ``inf`` whenever the aggregate includes such a pose, ``success`` is
    true and ``message`` says how many poses are singular.

``~/optimize_design`` (balance_msgs/action/OptimizeDesign)
    :func:`~balance_estimators.gains.optimizer.optimize` (eq. 5.19) run in an executor
    thread (multi-threaded executor, reentrant callback group: the service keeps answering
    while an optimization runs). One feedback per generation (``generation`` 1-based, as the
    library's :class:`GenerationReport`); a cancel request ends the run after the current
    generation (in the final L-BFGS-B polish, before its next evaluation), the goal ends CANCELED with ``canceled = true`` and the best-so-far design.
    Candidates are evaluated through the library's ``executor`` argument: a process pool of
    ``workers`` processes (``workers`` 1 or ``executor: serial``: in-process) or Dask. The
    same ``seed`` gives the same result whatever the executor. One optimization runs at a
    time; a goal arriving meanwhile is aborted with a "busy" message. A goal that ran ends
    SUCCEEDED with ``success = true`` (converged, stalled or out of generations: the
    method's ``message`` says which) or CANCELED; a rejected one ABORTED, ``success = false``.

Empty request fields take the parameter defaults (``config/gain_optimizer.yaml``):
``family`` ("model": the MJCF at ``model_path`` standing on ``contact_frame``), ``gain``,
``norm``, ``aggregate``, ``method``; ``max_generations``/``population`` 0 take theirs;
empty ``parameters`` is the family's nominal design, empty ``lower``/``upper`` its bounds,
empty ``poses`` the key poses of ``key_pose_method``. ``polish``, ``tolerance`` and
``stall_generations`` are node parameters only.

Bad input never kills the node: it gives ``success = false`` and a ``message`` that names
the field (the library's :class:`~balance_estimators.errors.GainError` text). ``/diagnostics``
counts ``ok_evaluate``, ``ok_optimize``, ``ok_optimize_canceled``, ``rejected_<field>``
(e.g. ``rejected_poses``), ``rejected_busy`` and ``internal_error``, and shows the goal
``optimizing`` (or ``idle``).
"""

from __future__ import annotations

import functools
import math
import re
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from typing import TYPE_CHECKING, Any

from balance_estimators.errors import BalanceError, GainError
from balance_estimators.nodes.common import (
    DiagnosticsCounter,
    ParamSpec,
    declare_parameters,
    load_defaults,
    log_up_when_spinning,
    require_ros,
    run_node,
)

__all__ = [
    "CONFIG",
    "EXECUTORS",
    "KEY_POSE_METHODS",
    "NODE_NAME",
    "bounds_from",
    "check_choices",
    "choices",
    "error_field",
    "main",
    "make_node",
    "make_pool",
    "param_specs",
    "square_matrix",
    "unpack_poses",
]

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    FloatArray = NDArray[np.float64]

NODE_NAME = "gain_optimizer_node"
EXE = "gain_optimizer_node"
CONFIG = "gain_optimizer.yaml"
KEY_POSE_METHODS = ("default", "grid", "lhs", "step")
EXECUTORS = ("process", "serial", "dask")


@functools.cache
def choices() -> dict[str, tuple[str, ...]]:
    """The allowed values of the string parameters (the library's own lists)."""
    from balance_estimators.gains.families import FAMILIES
    from balance_estimators.gains.objectives import AGGREGATES, NORMS
    from balance_estimators.gains.optimizer import METHODS

    return {
        "family": (*FAMILIES, "model"),
        "norm": NORMS,
        "aggregate": AGGREGATES,
        "key_pose_method": KEY_POSE_METHODS,
        "method": METHODS,
        "executor": EXECUTORS,
    }


def param_specs() -> list[ParamSpec]:
    """Descriptions, ranges and choices of every parameter (defaults: the YAML)."""
    c = choices()
    return [
        ParamSpec("family", "mechanism family of requests that leave it empty", choices=c["family"]),
        ParamSpec("model_path", 'MJCF robot (free flyer) of family "model"', read_only=True),
        ParamSpec("contact_frame", 'stance sole frame of family "model" (the passive contact)', read_only=True),
        ParamSpec("gain", "gain of requests that leave it empty (Table 5.1, suffix :x :y :xy ...)"),
        ParamSpec("norm", "induced norm of requests that leave it empty (eqs. 5.26-5.30)", choices=c["norm"]),
        ParamSpec("aggregate", "pose aggregate of requests that leave it empty (mean: eq. 5.20)", choices=c["aggregate"]),
        ParamSpec("key_pose_method", "key poses of requests with empty poses (default: the family's set)", choices=c["key_pose_method"]),
        ParamSpec("key_pose_count", "lhs: number of key poses; grid: points per joint; step: samples per step", min=1, max=1_000_000),
        ParamSpec("key_pose_seed", "seed of the lhs key poses", min=0, max=2**31 - 1),
        ParamSpec("method", "global optimizer of goals that leave it empty", choices=c["method"]),
        ParamSpec("max_generations", "generation budget of goals with max_generations 0", min=1, max=1_000_000),
        ParamSpec("population", "candidates per generation of goals with population 0 (0: method default)", min=0, max=100_000),
        ParamSpec("polish", "finish with a bounded L-BFGS-B and snap optima onto bounds"),
        ParamSpec("tolerance", "convergence tolerance (DE population spread, CMA-ES tolfun)", min=0.0, max=1.0),
        ParamSpec("stall_generations", "stop after this many generations without improvement (0: off)", min=0, max=1_000_000),
        ParamSpec("executor", "where candidates are evaluated: process pool, serial (in-process) or dask", choices=c["executor"], read_only=True),
        ParamSpec("workers", "processes of the process pool or LocalCluster (1: in-process)", min=1, max=256, read_only=True),
        ParamSpec("dask_scheduler_address", "executor dask: scheduler address (empty: a LocalCluster of workers processes)", read_only=True),
    ]  # fmt: skip


_FIELD = re.compile(r"^\s*([A-Za-z_]+)")


def error_field(exc: BaseException) -> str:
    """The request field a library error names (its first word: ``poses: ...`` → ``poses``)."""
    m = _FIELD.match(str(exc))
    return m.group(1) if m else "request"


def check_choices(values: dict[str, Any]) -> str | None:
    """Why a set of parameter values is inconsistent, or None when it is fine."""
    for name, allowed in choices().items():
        if name in values and values[name] not in allowed:
            return f'{name} "{values[name]}" is not one of {", ".join(allowed)}'
    if values.get("family") == "model" and not values.get("model_path"):
        return 'family "model" needs model_path (an MJCF robot with a free flyer)'
    return None


def square_matrix(values: Sequence[float], field: str) -> FloatArray | None:
    """A row-major square matrix from a flat message array (empty: None = identity).

    Raises:
        GainError: naming ``field`` when the length is not a perfect square.
    """
    import numpy as np

    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return None
    k = math.isqrt(a.size)
    if k * k != a.size:
        raise GainError(f"{field}: expected a row-major square matrix; got {a.size} values")
    return a.reshape(k, k)


def unpack_poses(
    values: Sequence[float], pose_dim: int, family_dim: int, family: str
) -> FloatArray | None:
    """Key poses (N, pose_dim) from a row-major flat array (empty: None = default poses).

    ``pose_dim`` 0 stands for the family's dimension.

    Raises:
        GainError: naming ``pose_dim`` or ``poses`` when they do not fit the family.
    """
    import numpy as np

    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return None
    dim = int(pose_dim) or family_dim
    if dim != family_dim:
        raise GainError(
            f'pose_dim: family "{family}" has poses of dimension {family_dim}; got {pose_dim}'
        )
    if a.size % dim != 0:
        raise GainError(f"poses: {a.size} values are not a whole number of {dim}-dimensional poses")
    return a.reshape(-1, dim)


def bounds_from(lower: Sequence[float], upper: Sequence[float]) -> FloatArray | None:
    """(n, 2) design bounds from the goal's ``lower``/``upper`` (both empty: None = defaults).

    Raises:
        GainError: naming ``lower``/``upper`` when their lengths differ.
    """
    import numpy as np

    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    if lo.size == 0 and hi.size == 0:
        return None
    if lo.size != hi.size:
        raise GainError(
            f"lower/upper: expected one bound each per parameter; got {lo.size} and {hi.size}"
        )
    return np.column_stack([lo, hi])


def make_pool(kind: str, workers: int, address: str = "") -> tuple[Executor, Callable[[], None]]:
    """A candidate executor for :func:`optimize` and the function that shuts it down.

    ``process``: a ``ProcessPoolExecutor`` of ``workers`` processes forked from a forkserver
    that has imported the gains library once (safe from a process running threads, and a
    worker starts without re-importing numpy/scipy); ``dask``: the executor of a
    ``distributed.Client`` at ``address`` (empty: a LocalCluster of ``workers`` processes).
    """
    if kind == "dask":
        from distributed import Client, LocalCluster

        if address:
            client = Client(address)
            return client.get_executor(), client.close
        cluster = LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                               dashboard_address=None)  # fmt: skip
        client = Client(cluster)

        def close() -> None:
            client.close()
            cluster.close()

        return client.get_executor(), close
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["balance_estimators.gains.optimizer"])
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint)
    return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)


def _ignore_sigint() -> None:
    """Pool-worker initializer: Ctrl-C in a terminal reaches the whole process group; only
    the node handles it (and stops its pool), workers do not print tracebacks."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    import numpy as np
    from balance_msgs.action import OptimizeDesign
    from balance_msgs.srv import EvaluateGains
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.action import ActionServer, CancelResponse
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.node import Node

    from balance_estimators.errors import ConfigError
    from balance_estimators.gains.evaluate import GainWeights, evaluate
    from balance_estimators.gains.families import Family, get_family
    from balance_estimators.gains.optimizer import GenerationReport, SerialExecutor, optimize

    class GainOptimizerNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            p = declare_parameters(self, param_specs(), load_defaults(NODE_NAME, CONFIG))
            reason = check_choices(p)
            if reason:
                raise ConfigError(reason)
            self.add_on_set_parameters_callback(self._on_set_parameters)
            self._lock = threading.Lock()
            self._stopping = threading.Event()
            self._idle = threading.Condition(self._lock)
            self._running: str | None = None
            self._model_family: Family | None = None
            self._pool_lock = threading.Lock()
            self._pool: Executor | None = None
            self._pool_close: Callable[[], None] | None = None
            self.diag = DiagnosticsCounter(self, "design queries")
            self.diag.values["optimizing"] = "idle"
            group = ReentrantCallbackGroup()
            self.create_service(
                EvaluateGains, "~/evaluate_gains", self.on_evaluate, callback_group=group
            )
            self._action = ActionServer(
                self,
                OptimizeDesign,
                "~/optimize_design",
                self.on_optimize,
                cancel_callback=lambda _goal: CancelResponse.ACCEPT,
                callback_group=group,
            )
            kind, workers = p["executor"], p["workers"]
            in_process = kind == "serial" or (kind == "process" and workers <= 1)
            where = "in-process" if in_process else f"{kind}, {workers} workers"
            up = (
                f"{NODE_NAME} up: ~/evaluate_gains, ~/optimize_design "
                f"(default family {p['family']}, gain {p['gain']}, {p['method']}, {where})"
            )
            # logged from the first spin: "up" means the executor is serving requests
            log_up_when_spinning(self, up)

        # -- parameters --------------------------------------------------------------
        def _p(self, name: str) -> Any:
            return self.get_parameter(name).value

        def _on_set_parameters(self, params: list[Any]) -> Any:
            values = {name: self._p(name) for name in ("family", "model_path")}
            values.update({q.name: q.value for q in params})
            reason = check_choices(values)
            return SetParametersResult(successful=reason is None, reason=reason or "")

        # -- request → library arguments -----------------------------------------------
        def _family(self, name: str) -> Family:
            name = name or self._p("family")
            if name != "model":
                return get_family(name)
            if self._model_family is None:
                from balance_estimators.gains.pinocchio_family import PinocchioFamily

                if not self._p("model_path"):
                    raise GainError('family: "model" needs the node parameter model_path')
                self._model_family = PinocchioFamily.from_mjcf(
                    self._p("model_path"), self._p("contact_frame")
                )
            return self._model_family

        def _query(self, req: Any) -> dict[str, Any]:
            """The arguments shared by evaluate and optimize, validated field by field."""
            fam = self._family(req.family)
            poses = unpack_poses(req.poses, req.pose_dim, fam.pose_dim, fam.name)
            if poses is None and self._p("key_pose_method") != "default":
                poses = fam.key_poses(
                    self._p("key_pose_method"), self._p("key_pose_count"), self._p("key_pose_seed")
                )
            weights = GainWeights(
                output=square_matrix(req.output_weights, "output_weights"),
                input=square_matrix(req.input_weights, "input_weights"),
            )
            return {
                "family": fam,
                "poses": poses,
                "gain": req.gain or self._p("gain"),
                "norm": req.norm or self._p("norm"),
                "weights": weights,
                "aggregate": req.aggregate or self._p("aggregate"),
            }

        def _reject(self, exc: BaseException) -> str:
            field = error_field(exc)
            self.diag.count(f"rejected_{field}", f"request rejected: {exc}")
            return str(exc)

        # -- ~/evaluate_gains ----------------------------------------------------------
        def on_evaluate(self, req: Any, res: Any) -> Any:
            """EvaluateGains → evaluate(...): numbers as the library computes them."""
            try:
                q = self._query(req)
                r = evaluate(parameters=np.asarray(req.parameters, dtype=np.float64), **q)
            except BalanceError as exc:
                res.success, res.message = False, self._reject(exc)
                return res
            except Exception as exc:  # a library bug must not kill the node
                self.get_logger().error(f"evaluate_gains failed: {exc!r}")
                self.diag.count("internal_error")
                res.success, res.message = False, f"internal error: {exc!r}"
                return res
            n, rows, cols = r.gains.shape
            res.success = True
            res.objective = float(r.objective)
            res.per_pose = r.per_pose.tolist()
            res.gains = r.gains.ravel().tolist()
            res.rows, res.cols = rows, cols
            k = int(np.count_nonzero(r.singular))
            res.message = f"{r.family} {r.gain} {r.norm}-norm {r.aggregate} over {n} poses" + (
                f"; {k} singular poses (|c| = 0): their per_pose and gains are inf" if k else ""
            )
            self.diag.count("ok_evaluate")
            return res

        # -- ~/optimize_design ---------------------------------------------------------
        def _executor(self) -> Executor:
            """The candidate executor (created once, shared by goals, shut down with the node)."""
            kind, workers = self._p("executor"), int(self._p("workers"))
            if kind == "serial" or (kind == "process" and workers <= 1):
                return SerialExecutor()
            with self._pool_lock:
                if self._stopping.is_set():
                    raise RuntimeError("the node is shutting down")
                if self._pool is None:
                    self._pool, self._pool_close = make_pool(
                        kind, workers, self._p("dask_scheduler_address")
                    )
                return self._pool

        def _drop_executor(self) -> None:
            with self._pool_lock:
                close, self._pool, self._pool_close = self._pool_close, None, None
            if close is not None:
                close()

        def on_optimize(self, goal: Any) -> Any:
            """OptimizeDesign → optimize(...) with feedback per generation and cancel."""
            result = OptimizeDesign.Result()
            gid = bytes(goal.goal_id.uuid).hex()[:8]
            with self._lock:
                busy = self._running
                if busy is None:
                    self._running = gid
                    self.diag.values["optimizing"] = gid
            if busy is not None:
                result.message = f"busy: goal {busy} is optimizing; send this goal when it ends"
                self.diag.count("rejected_busy", f"goal {gid} rejected: {result.message}")
                goal.abort()
                return result
            try:
                return self._optimize(goal, result)
            finally:
                with self._lock:
                    self._running = None
                    self.diag.values["optimizing"] = "idle"
                    self._idle.notify_all()

        def _optimize(self, goal: Any, result: Any) -> Any:
            req = goal.request

            def on_generation(rep: GenerationReport) -> bool:
                if self._stopping.is_set() or not self.context.ok():
                    return True  # shutting down: end after this generation
                goal.publish_feedback(
                    OptimizeDesign.Feedback(
                        generation=rep.generation,
                        best_objective=float(rep.best_objective),
                        best_parameters=rep.best_parameters.tolist(),
                        evaluations=rep.evaluations,
                    )
                )
                return bool(goal.is_cancel_requested)

            try:
                q = self._query(req)
                res = optimize(
                    bounds=bounds_from(req.lower, req.upper),
                    method=req.method or self._p("method"),
                    seed=int(req.seed),
                    max_generations=int(req.max_generations or self._p("max_generations")),
                    population=int(req.population or self._p("population")) or None,
                    executor=self._executor(),
                    on_generation=on_generation,
                    polish=bool(self._p("polish")),
                    tol=float(self._p("tolerance")),
                    stall_generations=int(self._p("stall_generations")) or None,
                    should_stop=lambda: bool(goal.is_cancel_requested),
                    **q,
                )
            except BalanceError as exc:
                result.success, result.message = False, self._reject(exc)
                goal.abort()
                return result
            except Exception as exc:  # a broken pool or a library bug must not kill the node
                if not self.context.ok():  # shut down mid-generation
                    self._end(goal.abort)
                    return result
                self.get_logger().error(f"optimize_design failed: {exc!r}")
                self.diag.count("internal_error")
                if not self._stopping.is_set():
                    self._drop_executor()  # a fresh pool for the next goal
                result.success, result.message = False, f"internal error: {exc!r}"
                goal.abort()
                return result
            result.best_parameters = res.parameters.tolist()
            result.best_objective = float(res.objective)
            result.evaluations = res.evaluations
            result.generations = res.generations
            result.canceled = res.canceled
            # a run that ends by its budget is a normal end (scipy flags it unsuccessful);
            # success=false is kept for rejected goals and errors
            result.success = True
            result.message = res.message
            if res.canceled and goal.is_cancel_requested:
                result.message = "canceled: best design so far"
                self.diag.count("ok_optimize_canceled")
                self._end(goal.canceled)
            elif res.canceled:  # the node is shutting down
                result.success = False
                result.message = "node shutting down: best design so far"
                self._end(goal.abort)
            else:
                self.diag.count("ok_optimize")
                self._end(goal.succeed)
            return result

        def _end(self, transition: Callable[[], None]) -> None:
            """End a goal; after shutdown its state still changes but can no longer be
            published (rclpy would otherwise abort it again and log an unretrieved error)."""
            try:
                transition()
            except Exception:
                if self.context.ok():
                    raise

        def destroy_node(self) -> None:
            """Stop a running optimization after its current generation, then the pool."""
            self._stopping.set()
            with self._lock:
                self._idle.wait_for(lambda: self._running is None, timeout=30.0)
            self._drop_executor()
            super().destroy_node()

    return GainOptimizerNode()


def _executor() -> Any:
    """Four threads: the optimization holds one, the service and actions the others."""
    from rclpy.executors import MultiThreadedExecutor

    return MultiThreadedExecutor(num_threads=4)


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation gain_optimizer_node``)."""
    require_ros(EXE)
    return run_node(EXE, make_node, executor=_executor)


if __name__ == "__main__":
    sys.exit(main())

"""gain_optimizer_node over real DDS: ~/evaluate_gains and ~/optimize_design against the library.

The node runs in its own process with its YAML defaults (a 2-process pool evaluates the
candidates); this process calls it and computes the same queries in-process with
:func:`evaluate` / :func:`optimize` (inline executor), which must agree bit for bit.
"""

from __future__ import annotations

import math
import signal
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from action_msgs.msg import GoalStatus  # noqa: E402
from balance_msgs.action import OptimizeDesign  # noqa: E402
from balance_msgs.srv import EvaluateGains  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from ros_util import ROOT, peer_process, wait_for  # noqa: E402

from balance_estimators.gains import SerialExecutor, evaluate, get_family, optimize  # noqa: E402
from balance_estimators.gains.optimizer import GenerationReport  # noqa: E402
from balance_estimators.nodes.common import load_defaults  # noqa: E402

pytestmark = pytest.mark.dds
NODE = ROOT / "balance_estimators/nodes/gain_optimizer_node.py"
SERVICE = "/gain_optimizer_node/evaluate_gains"
ACTION = "/gain_optimizer_node/optimize_design"
DEFAULTS = load_defaults("gain_optimizer_node", "gain_optimizer.yaml")
# the node parameters a goal cannot carry, as optimize() keywords
NODE_KW: dict[str, Any] = {
    "polish": DEFAULTS["polish"],
    "tol": DEFAULTS["tolerance"],
    "stall_generations": DEFAULTS["stall_generations"] or None,
}
IP2_POSES = get_family("ip2").key_poses("grid", 3)  # 9 poses
B5 = get_family("biped5_3d")
B5_POSES = B5.key_poses("lhs", 32, seed=1)
B5_LOWER = B5.lower.copy()
B5_UPPER = np.concatenate([B5.upper[:4], B5.lower[4:]])  # 4 free parameters, 6 fixed


class Client:
    """A test-side node with a service client and an action client of the gain node."""

    def __init__(self) -> None:
        self.node = rclpy.create_node("test_gain_optimizer_node")
        self.evaluate = self.node.create_client(EvaluateGains, SERVICE)
        self.action = ActionClient(self.node, OptimizeDesign, ACTION)
        assert self.evaluate.wait_for_service(timeout_sec=20.0)
        assert self.action.wait_for_server(timeout_sec=20.0)

    def spin(self) -> None:
        rclpy.spin_once(self.node, timeout_sec=0.05)

    def wait(self, predicate: Callable[[], bool], timeout: float = 60.0) -> None:
        assert wait_for(predicate, self.spin, timeout), "no answer from gain_optimizer_node"

    def call(self, **fields: Any) -> Any:
        fut = self.evaluate.call_async(EvaluateGains.Request(**fields))
        self.wait(fut.done)
        return fut.result()

    def send(self, feedback: list[Any], **fields: Any) -> Any:
        """Send a goal; return its handle (feedback messages are appended to ``feedback``)."""
        fut = self.action.send_goal_async(
            OptimizeDesign.Goal(**fields), feedback_callback=lambda m: feedback.append(m.feedback)
        )
        self.wait(fut.done)
        handle = fut.result()
        assert handle.accepted
        return handle

    def result(self, handle: Any) -> Any:
        fut = handle.get_result_async()
        self.wait(fut.done)
        return fut.result()


@pytest.fixture(scope="module")
def gains_node() -> Iterator[Any]:
    """The node under test, with its YAML defaults; at the end its log has no traceback."""
    with peer_process(NODE, ready=" up") as proc:
        yield proc
    assert proc.stdout is not None
    log = proc.stdout.read()
    assert proc.returncode == 0 and "Traceback" not in log, log


@pytest.fixture(scope="module")
def client(gains_node: Any) -> Iterator[Client]:
    rclpy.init()
    c = Client()
    yield c
    c.action.destroy()
    c.node.destroy_node()
    rclpy.shutdown()


def _goal_fields(poses: np.ndarray, **kw: Any) -> dict[str, Any]:
    return {"poses": poses.ravel().tolist(), "pose_dim": poses.shape[1], **kw}


def test_evaluate_returns_the_library_numbers(client: Client) -> None:
    """A weighted 3D query (W_G 2x2, W_a 6x6 non-diagonal) gives exactly evaluate()'s numbers,
    gains row-major n_poses x rows x cols."""
    poses = B5.key_poses("lhs", 4, seed=3)
    x = 0.5 * (B5.lower + B5.upper) + 0.02
    w_out = np.array([[2.0, 0.3], [0.3, 1.0]])
    w_in = np.eye(6) * 3.0 + 0.2  # symmetric positive definite, all entries non-zero
    ref = evaluate("biped5_3d", x, poses, "Go:xy", "inf", (w_out, w_in), "median")
    res = client.call(
        family="biped5_3d",
        parameters=x.tolist(),
        gain="Go:xy",
        norm="inf",
        output_weights=w_out.ravel().tolist(),
        input_weights=w_in.ravel().tolist(),
        aggregate="median",
        **_goal_fields(poses),
    )
    assert res.success, res.message
    assert (res.rows, res.cols) == ref.gains.shape[1:] == (2, 6)
    assert res.objective == ref.objective
    assert list(res.per_pose) == ref.per_pose.tolist()
    assert list(res.gains) == ref.gains.ravel().tolist()


def test_evaluate_empty_fields_take_the_defaults(client: Client) -> None:
    """Empty parameters, weights, norm and aggregate are the nominal design, identity, the
    YAML norm and aggregate; pose_dim 0 reads poses at the family's dimension."""
    ref = evaluate("ip2", None, IP2_POSES, "Gv", DEFAULTS["norm"], None, DEFAULTS["aggregate"])
    res = client.call(family="ip2", gain="Gv", poses=IP2_POSES.ravel().tolist())
    assert res.success, res.message
    assert res.objective == ref.objective and list(res.gains) == ref.gains.ravel().tolist()


def test_singular_pose_is_inf_in_the_response(client: Client) -> None:
    """A pose with the COM on the contact (|c| = 0, Gω undefined) is not an error: its per-pose
    objective and gain entries are +inf, as is the mean, and the message says so."""
    poses = np.array([[0.0, math.pi], [0.1, 0.2]])  # q2 = π puts m2 opposite m1: c = 0
    res = client.call(family="ip2", parameters=[0.5, 1.0, 0.5, 1.0], gain="Gw",
                      aggregate="mean", **_goal_fields(poses))  # fmt: skip
    assert res.success and "1 singular" in res.message
    assert res.objective == math.inf and res.per_pose[0] == math.inf and res.gains[0] == math.inf
    assert math.isfinite(res.per_pose[1]) and math.isfinite(res.gains[1])


BAD_EVALUATE: dict[str, tuple[dict[str, Any], str]] = {
    "unknown family": ({"family": "ip9"}, "family"),
    "poses of the wrong dimension": ({"poses": [0.1, 0.2, 0.3], "pose_dim": 3}, "pose_dim"),
    "poses not a whole number of poses": ({"poses": [0.1, 0.2, 0.3], "pose_dim": 2}, "poses"),
    "non-finite poses": ({"poses": [0.1, math.nan], "pose_dim": 2}, "poses"),
    "wrong number of parameters": ({"parameters": [0.5, 1.0]}, "parameters"),
    "weights not square": ({"input_weights": [1.0, 2.0]}, "input_weights"),
    "weights of the wrong size": ({"output_weights": [1.0, 0.0, 0.0, 1.0]}, "output_weights"),
    "weights not positive definite": ({"input_weights": [-1.0]}, "input_weights"),
    "unknown gain": ({"gain": "Gq"}, "gain"),
    "unknown norm": ({"norm": "3"}, "norm"),
    "unknown aggregate": ({"aggregate": "max"}, "aggregate"),
}


@pytest.mark.parametrize("case", list(BAD_EVALUATE), ids=list(BAD_EVALUATE))
def test_bad_evaluate_request_names_the_field(client: Client, gains_node: Any, case: str) -> None:
    """Each malformed request gives success=false and a message naming the bad field; the
    node keeps running."""
    fields, name = BAD_EVALUATE[case]
    base: dict[str, Any] = {"family": "ip2", "gain": "Gv", "poses": [0.1, 0.2], "pose_dim": 2}
    res = client.call(**{**base, **fields})
    assert not res.success
    assert res.message.startswith(name), res.message
    assert gains_node.poll() is None


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"lower": [0.1, 0.5, 0.1, 0.1], "upper": [0.9, 0.4, 1.0, 1.0]}, "bounds"),  # min > max
        ({"lower": [0.1, 0.1], "upper": [0.9, 1.0, 1.0]}, "lower/upper"),
        ({"method": "simplex"}, "method"),
        ({"family": "nope"}, "family"),
    ],
    ids=["min > max", "mismatched lengths", "unknown method", "unknown family"],
)
def test_bad_goal_aborts_naming_the_field(
    client: Client, fields: dict[str, Any], name: str
) -> None:
    """A malformed goal ends ABORTED with success=false and the field in the message."""
    goal = {"family": "ip2", "gain": "Go", "max_generations": 3, "population": 6}
    handle = client.send([], **{**goal, **fields})
    res = client.result(handle)
    assert res.status == GoalStatus.STATUS_ABORTED
    assert not res.result.success and res.result.message.startswith(name), res.result.message
    if name == "bounds":
        assert "min > max" in res.result.message and "c1/l1" in res.result.message


def test_optimize_streams_feedback_and_matches_the_library(client: Client) -> None:
    """One feedback per generation equal to the library's GenerationReports, and the result
    equals optimize() with the same seed (the node's 2-process pool vs inline)."""
    history: list[GenerationReport] = []
    kw = {"gain": "Go", "norm": "2", "aggregate": "mean", "seed": 7}
    ref = optimize("ip2", None, IP2_POSES, max_generations=4, population=8,
                   executor=SerialExecutor(), on_generation=history.append, **kw, **NODE_KW)  # type: ignore[arg-type]  # fmt: skip
    feedback: list[Any] = []
    handle = client.send(feedback, family="ip2", max_generations=4, population=8, **kw,
                         **_goal_fields(IP2_POSES))  # fmt: skip
    res = client.result(handle)
    assert res.status == GoalStatus.STATUS_SUCCEEDED
    r = res.result
    assert r.success and not r.canceled
    assert list(r.best_parameters) == ref.parameters.tolist() and r.best_objective == ref.objective
    assert (r.generations, r.evaluations) == (ref.generations, ref.evaluations)
    assert r.generations == 4
    client.wait(lambda: len(feedback) >= len(history))
    assert [f.generation for f in feedback] == [h.generation for h in history] == [1, 2, 3, 4]
    for f, h in zip(feedback, history, strict=True):
        assert f.best_objective == h.best_objective and f.evaluations == h.evaluations
        assert list(f.best_parameters) == h.best_parameters.tolist()


@pytest.mark.parametrize(
    "fields",
    [
        {"population": 0},  # the YAML's 60 > 2 × 2⁴ corners of ip2 (was a shape error)
        {"population": 8, "method": "cma"},  # cma seeds itself with seed + 1 (was > 2³² − 1)
    ],
    ids=["default population", "cma"],
)
def test_goal_with_the_largest_seed_succeeds_and_matches_the_library(
    client: Client, fields: dict[str, Any]
) -> None:
    """An ip2 goal with the uint32 field's largest seed, 2³² − 1, with the node's default
    population (corner seeding with fewer corners than half of it) or with CMA-ES, ends
    SUCCEEDED with optimize()'s result (it was aborted as an internal error)."""
    seed = 2**32 - 1
    method = fields.get("method", DEFAULTS["method"])
    population = fields["population"] or DEFAULTS["population"]
    ref = optimize("ip2", None, IP2_POSES, "Go", method=method, seed=seed, max_generations=2,
                   population=population, executor=SerialExecutor(), **NODE_KW)  # fmt: skip
    handle = client.send([], family="ip2", gain="Go", seed=seed, max_generations=2,
                         **fields, **_goal_fields(IP2_POSES))  # fmt: skip
    res = client.result(handle)
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.message
    assert res.result.success and list(res.result.best_parameters) == ref.parameters.tolist()
    assert res.result.best_objective == ref.objective


def _b5_goal(**kw: Any) -> dict[str, Any]:
    """A goal whose generations take long enough to be interrupted (4 free parameters)."""
    return {"family": "biped5_3d", "gain": "Go:xy", "seed": 5, "population": 16,
            "max_generations": 100_000, "lower": B5_LOWER.tolist(), "upper": B5_UPPER.tolist(),
            **_goal_fields(B5_POSES), **kw}  # fmt: skip


def test_cancel_returns_the_best_design_so_far(client: Client) -> None:
    """Canceling a running goal ends it CANCELED with canceled=true and the best-so-far
    design: the last feedback, and what optimize() returns stopped at that generation."""
    feedback: list[Any] = []
    handle = client.send(feedback, **_b5_goal())
    client.wait(lambda: len(feedback) >= 2)
    cancel = handle.cancel_goal_async()
    client.wait(cancel.done)
    res = client.result(handle)
    assert res.status == GoalStatus.STATUS_CANCELED
    r = res.result
    assert r.canceled and r.generations >= 2
    client.wait(lambda: len(feedback) >= r.generations)
    assert feedback[-1].generation == r.generations
    assert list(r.best_parameters) == list(feedback[-1].best_parameters)
    assert r.best_objective == feedback[-1].best_objective
    ref = optimize(B5, np.column_stack([B5_LOWER, B5_UPPER]), B5_POSES, "Go:xy", seed=5,
                   population=16, max_generations=100_000, executor=SerialExecutor(),
                   on_generation=lambda rep: rep.generation >= r.generations, **NODE_KW)  # fmt: skip
    assert ref.canceled and list(r.best_parameters) == ref.parameters.tolist()
    assert r.best_objective == ref.objective and r.evaluations == ref.evaluations


def test_evaluate_is_answered_while_an_optimization_runs(client: Client) -> None:
    """While a goal is optimizing (feedback arriving, no result yet) the service answers, and
    a second goal is refused as busy instead of queuing behind it."""
    feedback: list[Any] = []
    handle = client.send(feedback, **_b5_goal())
    result = handle.get_result_async()
    client.wait(lambda: len(feedback) >= 1)
    fut = client.evaluate.call_async(
        EvaluateGains.Request(family="ip2", gain="Gv", poses=IP2_POSES.ravel().tolist())
    )
    client.wait(fut.done)
    assert not result.done(), "the optimization ended before the service answered"
    assert fut.result().success
    second = client.result(
        client.send([], family="ip2", gain="Go", max_generations=3, population=6)
    )
    assert second.status == GoalStatus.STATUS_ABORTED and second.result.message.startswith("busy")
    assert not result.done()
    cancel = handle.cancel_goal_async()
    client.wait(cancel.done)
    client.wait(result.done)
    assert result.result().status == GoalStatus.STATUS_CANCELED


def _diagnostic_counts(client: Client) -> Callable[[], dict[str, int]]:
    """Subscribe to /diagnostics; return a getter of the node's latest counters."""
    from diagnostic_msgs.msg import DiagnosticArray

    latest: dict[str, int] = {}

    def on_msg(msg: Any) -> None:
        for status in msg.status:
            if status.name.startswith("gain_optimizer_node"):
                latest.clear()
                latest.update({kv.key: int(kv.value) for kv in status.values if kv.value.isdigit()})

    client.node.create_subscription(DiagnosticArray, "/diagnostics", on_msg, 10)
    return lambda: dict(latest)


def test_diagnostics_count_requests_and_rejections_by_field(client: Client) -> None:
    """/diagnostics counts served evaluations and rejections under the field's name."""
    counts = _diagnostic_counts(client)
    client.wait(lambda: bool(counts()))
    before = counts()
    assert client.call(family="ip2", gain="Gv", poses=[0.1, 0.2]).success
    assert not client.call(family="ip2", gain="Gv", poses=[0.1, 0.2], norm="7").success

    def moved() -> bool:
        now = counts()
        return now.get("ok_evaluate", 0) > before.get("ok_evaluate", 0) and now.get(
            "rejected_norm", 0
        ) > before.get("rejected_norm", 0)

    client.wait(moved)
    now = counts()
    assert now["ok_evaluate"] == before.get("ok_evaluate", 0) + 1
    assert now["rejected_norm"] == before.get("rejected_norm", 0) + 1


def test_parameters_have_descriptors_and_choices_are_enforced(client: Client) -> None:
    """workers is read-only with its range; an unknown method and family "model" without
    model_path are refused with a reason; a valid method is accepted."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    params = AsyncParameterClient(client.node, "gain_optimizer_node")
    assert params.wait_for_services(timeout_sec=10.0)
    fut = params.describe_parameters(["workers", "method"])
    client.wait(fut.done)
    workers, method = fut.result().descriptors
    assert workers.read_only and workers.description
    assert (workers.integer_range[0].from_value, workers.integer_range[0].to_value) == (1, 256)
    assert "cma" in method.additional_constraints

    def set_param(name: str, value: Any) -> Any:
        f = params.set_parameters([Parameter(name, value=value)])
        client.wait(f.done)
        return f.result().results[0]

    bad = set_param("method", "simplex")
    assert not bad.successful and "method" in bad.reason
    bad = set_param("family", "model")
    assert not bad.successful and "model_path" in bad.reason
    assert not set_param("workers", 3).successful
    assert set_param("method", "cma").successful
    assert set_param("method", DEFAULTS["method"]).successful


def test_model_family_from_the_mjcf_parameter(client: Client) -> None:
    """family "model" evaluates the MJCF robot of model_path on contact_frame, as the
    library's PinocchioFamily does (empty poses: its neutral stance)."""
    from balance_estimators.gains.pinocchio_family import PinocchioFamily

    model = ROOT / "sim_bridge/models/biped.xml"
    args = ("--ros-args", "-p", "family:=model", "-p", f"model_path:={model}",
            "-p", "workers:=1", "-r", "__node:=gain_model_node")  # fmt: skip
    fam = PinocchioFamily.from_mjcf(model, DEFAULTS["contact_frame"])
    ref = evaluate(fam, None, None, "Go:xy")
    with peer_process(NODE, *args, ready=" up"):
        cli = client.node.create_client(EvaluateGains, "/gain_model_node/evaluate_gains")
        assert cli.wait_for_service(timeout_sec=20.0)
        fut = cli.call_async(EvaluateGains.Request(gain="Go:xy"))
        client.wait(fut.done)
        res = fut.result()
        assert res.success, res.message
        assert res.objective == ref.objective and list(res.gains) == ref.gains.ravel().tolist()
        client.node.destroy_client(cli)


def test_sigint_while_optimizing_exits_cleanly(client: Client) -> None:
    """Ctrl-C during an optimization stops it after the current generation, ends the goal,
    shuts the worker pool down and exits 0 without a traceback or unfinished-goal errors."""
    args = ("--ros-args", "-r", "__node:=gain_sigint_node")
    with peer_process(NODE, *args, ready=" up") as proc:
        action = ActionClient(client.node, OptimizeDesign, "/gain_sigint_node/optimize_design")
        assert action.wait_for_server(timeout_sec=20.0)
        feedback: list[Any] = []
        fut = action.send_goal_async(
            OptimizeDesign.Goal(**_b5_goal()), feedback_callback=lambda m: feedback.append(m)
        )
        client.wait(lambda: fut.done() and len(feedback) >= 2)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        action.destroy()
    assert proc.returncode == 0, out
    for noise in ("Traceback", "never retrieved", "Goal state not set"):
        assert noise not in out, out


def test_empty_poses_take_the_key_pose_parameters(client: Client) -> None:
    """With key_pose_method grid and key_pose_count 3, a request without poses is evaluated
    on the family's 3-per-joint grid (the same numbers as evaluate() on that grid)."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    params = AsyncParameterClient(client.node, "gain_optimizer_node")
    assert params.wait_for_services(timeout_sec=10.0)

    def set_params(**values: Any) -> None:
        f = params.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        client.wait(f.done)
        assert all(r.successful for r in f.result().results)

    set_params(key_pose_method="grid", key_pose_count=3)
    try:
        res = client.call(family="ip2", gain="Gv")
    finally:
        set_params(key_pose_method=DEFAULTS["key_pose_method"],
                   key_pose_count=DEFAULTS["key_pose_count"])  # fmt: skip
    ref = evaluate("ip2", None, IP2_POSES, "Gv", DEFAULTS["norm"], None, DEFAULTS["aggregate"])
    assert res.success, res.message
    assert list(res.per_pose) == ref.per_pose.tolist() and len(res.per_pose) == 9

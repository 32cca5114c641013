"""The optimizer: seeded reproducibility, executors (process pool, Dask), progress, cancel."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from balance_estimators.errors import GainError
from balance_estimators.gains.families import get_family
from balance_estimators.gains.optimizer import GenerationReport, SerialExecutor, optimize

_POSES = get_family("ip2").key_poses("grid", 5)
_KW = dict(poses=_POSES, gain="Go", seed=3, max_generations=15, population=12,
           corner_seeding=False)  # fmt: skip


def test_same_seed_same_result_across_executors() -> None:
    """Seeded runs agree bit for bit inline and on a 2-process pool."""
    a = optimize("ip2", executor=SerialExecutor(), **_KW)  # type: ignore[arg-type]
    with ProcessPoolExecutor(max_workers=2) as pool:
        b = optimize("ip2", executor=pool, **_KW)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.parameters, b.parameters)
    assert a.objective == b.objective and a.evaluations == b.evaluations


def test_dask_local_cluster_executor() -> None:
    """A Dask LocalCluster(n_workers=2, processes=True) executor gives the same result."""
    distributed = pytest.importorskip("distributed")
    ref = optimize("ip2", executor=SerialExecutor(), polish=False, **_KW)  # type: ignore[arg-type]
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = optimize("ip2", executor=client.get_executor(), polish=False, **_KW)  # type: ignore[arg-type]
    np.testing.assert_array_equal(res.parameters, ref.parameters)


def test_progress_callback_and_cancellation() -> None:
    """on_generation sees a non-decreasing best objective; returning True stops the run and
    the best-so-far design is returned."""
    seen: list[GenerationReport] = []

    def cb(rep: GenerationReport) -> bool:
        seen.append(rep)
        return rep.generation >= 3

    res = optimize("ip2", executor=SerialExecutor(), on_generation=cb, **_KW)  # type: ignore[arg-type]
    assert res.canceled and res.generations == 3 and len(seen) == 3
    best = [r.best_objective for r in seen]
    assert best == sorted(best)
    assert res.objective == seen[-1].best_objective
    np.testing.assert_array_equal(res.parameters, seen[-1].best_parameters)
    assert seen[-1].evaluations == 12 * 4  # initial population + 3 generations


def test_should_stop_ends_the_polish_with_the_best_design_so_far() -> None:
    """The polish has no generations for on_generation to stop: should_stop, asked before
    each of its evaluations, ends it at once (canceled, named in the message) with the best
    design so far, no worse than the unpolished run's and after no more evaluations than
    were allowed; never True, the run is the one without it."""
    unpolished = optimize("ip2", executor=SerialExecutor(), polish=False, **_KW)  # type: ignore[arg-type]
    full = optimize("ip2", executor=SerialExecutor(), **_KW)  # type: ignore[arg-type]
    polish_calls = full.evaluations - unpolished.evaluations
    assert polish_calls > 6 and full.objective > unpolished.objective
    asked: list[int] = []

    def stop_after_five() -> bool:
        asked.append(1)
        return len(asked) > 5

    res = optimize("ip2", executor=SerialExecutor(), should_stop=stop_after_five, **_KW)  # type: ignore[arg-type]
    assert res.canceled and res.success and res.message == "canceled by should_stop in the polish"
    assert res.evaluations == unpolished.evaluations + 5
    assert res.generations == unpolished.generations
    assert unpolished.objective <= res.objective <= full.objective
    never = optimize("ip2", executor=SerialExecutor(), should_stop=lambda: False, **_KW)  # type: ignore[arg-type]
    assert not never.canceled and never.evaluations == full.evaluations
    np.testing.assert_array_equal(never.parameters, full.parameters)


def test_fixed_parameters_and_cma() -> None:
    """Equal bounds fix a parameter (section 5.4); CMA-ES respects bounds and is seeded."""
    fam = get_family("ip2")
    bounds = np.column_stack([fam.lower, fam.upper])
    bounds[2] = (0.5, 0.5)
    kw = dict(_KW, method="cma", max_generations=10, population=8)
    kw.pop("corner_seeding")
    a = optimize("ip2", bounds=bounds, executor=SerialExecutor(), **kw)  # type: ignore[arg-type]
    b = optimize("ip2", bounds=bounds, executor=SerialExecutor(), **kw)  # type: ignore[arg-type]
    assert a.parameters[2] == 0.5
    assert np.all(a.parameters >= fam.lower) and np.all(a.parameters <= fam.upper)
    np.testing.assert_array_equal(a.parameters, b.parameters)


def test_bad_bounds_raise_naming_field() -> None:
    """min > max bounds, wrong shapes and unknown methods raise GainError."""
    fam = get_family("ip2")
    bounds = np.column_stack([fam.lower, fam.upper])
    bounds[1] = (0.9, 0.2)
    with pytest.raises(GainError, match=r"bounds.*c1/l1"):
        optimize("ip2", bounds=bounds, executor=SerialExecutor())
    with pytest.raises(GainError, match="bounds"):
        optimize("ip2", bounds=[(0, 1)], executor=SerialExecutor())
    with pytest.raises(GainError, match="method"):
        optimize("ip2", method="simplex", executor=SerialExecutor())


def test_ros_style_request_flat_arrays() -> None:
    """A request as the action sends it: (lower, upper) rows, flat row-major poses and
    weights, population 0 (default) -- runs and respects the bounds."""
    fam = get_family("biped5_3d")
    poses = fam.key_poses("lhs", 8).ravel()
    res = optimize("biped5_3d", np.vstack([fam.lower, fam.upper]), poses, "Go:xy", "2",
                   (np.eye(2).ravel(), np.ones(6)), "median", "differential_evolution", 1, 2,
                   0, SerialExecutor(), None, polish=False, corner_seeding=False)  # fmt: skip
    assert np.all(res.parameters >= fam.lower) and np.all(res.parameters <= fam.upper)
    assert res.evaluations == 3 * 15 * fam.n_parameters


def test_default_executor_is_a_process_pool() -> None:
    """executor=None runs on the default (forkserver) process pool with the same result."""
    ref = optimize("ip2", executor=SerialExecutor(), polish=False, **_KW)  # type: ignore[arg-type]
    res = optimize("ip2", executor=None, polish=False, **_KW)  # type: ignore[arg-type]
    np.testing.assert_array_equal(res.parameters, ref.parameters)


def test_stall_stop_converges_and_polishes() -> None:
    """stall_generations stops a converged run early (not canceled) and still polishes."""
    kw = dict(_KW, max_generations=200)
    res = optimize("ip2", executor=SerialExecutor(), stall_generations=10, **kw)  # type: ignore[arg-type]
    assert res.generations < 200 and not res.canceled and res.success
    assert "no improvement" in res.message
    np.testing.assert_array_equal(res.parameters, [0.1, 0.1, 0.1, 1.0])  # Table 6.2, Go


def test_corner_seeding_finds_the_best_bound_corner() -> None:
    """Corner seeding puts the best of the 2ⁿ bound corners into DE's first population:
    on the 3D 5-link biped (Go:xy) the result beats the 2D optimum of Table 6.6, which is
    only a local optimum in 3D."""
    fam = get_family("biped5_3d")
    poses = fam.key_poses("lhs", 64, seed=0)
    kw = dict(poses=poses, gain="Go:xy", seed=0, max_generations=5, population=20,
              executor=SerialExecutor(), polish=False)  # fmt: skip
    seeded = optimize("biped5_3d", corner_seeding=True, **kw)  # type: ignore[arg-type]
    corner_2d = np.array([3 / 4, 1 / 2, 1 / 4, 1 / 3, 3 / 4, 3 / 4, 1 / 4, 0, 0, 0])
    from balance_estimators.gains.evaluate import make_objective

    assert seeded.objective > make_objective(fam, poses, "Go:xy")(corner_2d)
    assert seeded.evaluations == 2**10 + 6 * 20


@pytest.mark.parametrize("family", ["ip2", "biped3"])
def test_corner_seeding_with_fewer_corners_than_half_the_population(family: str) -> None:
    """With the default population (15 per free parameter: 60 > 2 × 2⁴ corners) all 16
    corners seed the first population -- the best corner is already the first generation's
    best -- instead of a shape error."""
    from itertools import product

    from balance_estimators.gains.evaluate import make_objective

    fam = get_family(family)
    poses = fam.key_poses("grid", 3)
    seen: list[GenerationReport] = []
    res = optimize(family, poses=poses, gain="Go", seed=0, max_generations=1,
                   executor=SerialExecutor(), on_generation=seen.append, polish=False,
                   corner_seeding=True)  # fmt: skip
    assert res.evaluations == 2**4 + 2 * 15 * 4  # corners, initial population, 1 generation
    obj = make_objective(fam, poses, "Go")
    corners = [np.where(np.array(c), fam.upper, fam.lower) for c in product((0, 1), repeat=4)]
    assert seen[0].best_objective >= max(obj(c) for c in corners)


_IP3_POSES = get_family("ip3").key_poses("grid", 3)


def test_ip3_repair_keeps_fixed_parameters_and_user_bounds() -> None:
    """The ip3 mass projection (m3 ≥ ε) stays inside the user's box: a fixed m1/m = 0.7
    stays 0.7 in every report and the result, and bounds [0.4, 0.8] on m1/m, m2/m hold."""
    fam = get_family("ip3")
    kw = dict(poses=_IP3_POSES, gain="Go", seed=0, max_generations=5, population=10,
              executor=SerialExecutor(), corner_seeding=False)  # fmt: skip
    fixed = np.column_stack([fam.lower, fam.upper])
    fixed[0] = (0.7, 0.7)
    seen: list[GenerationReport] = []
    res = optimize("ip3", fixed, on_generation=seen.append, **kw)  # type: ignore[arg-type]
    for x in [res.parameters] + [r.best_parameters for r in seen]:
        assert x[0] == 0.7 and fam.lower[3] <= x[3] <= 0.2 + 1e-12
    box = np.column_stack([fam.lower, fam.upper])
    box[[0, 3]] = (0.4, 0.8)
    res = optimize("ip3", box, **kw)  # type: ignore[arg-type]
    x = res.parameters
    assert np.all(x >= box[:, 0]) and np.all(x <= box[:, 1])
    assert x[0] + x[3] <= 1 - 0.1 + 1e-12


@pytest.mark.parametrize(
    ("family", "row", "pair", "match"),
    [
        ("ip3", [0, 3], (0.5, 0.8), r"bounds: no design .*m3/m = 1 − m1/m − m2/m ≥ ε"),
        ("ip2", [0], (0.5, 1.2), r"bounds: max of m1/m = 1.2 .*expected 0 < m1/m < 1"),
        ("ip2", [2], (0.0, 1.0), r"bounds: min of l1 = 0 .*expected l1 > 0"),
        ("biped3", [0], (0.1, 0.6), r"bounds: max of m1/m = 0.6"),
        ("biped5_2d", [0], (0.0, 0.75), r"bounds: min of mb/m = 0"),
        ("biped5_3d", [7], (-0.1, 0.5), r"bounds: min of rb/lb = -0.1 .*expected rb/lb ≥ 0"),
    ],
)  # fmt: skip
def test_unphysical_or_infeasible_bounds_raise(
    family: str, row: list[int], pair: tuple[float, float], match: str
) -> None:
    """Bounds that allow a non-positive mass or length, or an ip3 box without a design with
    m3 ≥ ε, raise GainError naming the parameter(s) before any evaluation."""
    fam = get_family(family)
    bounds = np.column_stack([fam.lower, fam.upper])
    bounds[row] = pair
    with pytest.raises(GainError, match=match):
        optimize(family, bounds, executor=SerialExecutor(), max_generations=1)


@pytest.mark.parametrize("method", ["differential_evolution", "cma"])
def test_any_non_negative_seed_runs_reproducibly(method: str) -> None:
    """Seeds up to the action's uint32 maximum (and beyond) run and reproduce, for CMA-ES
    too (its own seed range is 1 … 2³² − 1); negative or non-integer seeds raise."""
    kw = dict(poses=_POSES, gain="Go", method=method, max_generations=2, population=8,
              executor=SerialExecutor(), polish=False)  # fmt: skip
    for seed in (2**32 - 1, 2**64 + 3):
        a = optimize("ip2", seed=seed, **kw)  # type: ignore[arg-type]
        b = optimize("ip2", seed=seed, **kw)  # type: ignore[arg-type]
        np.testing.assert_array_equal(a.parameters, b.parameters)
        assert a.seed == seed
    for bad in (-1, 1.5):
        with pytest.raises(GainError, match="seed: expected a non-negative integer"):
            optimize("ip2", seed=bad, **kw)  # type: ignore[arg-type]


def test_cma_seed_mapping_keeps_ordinary_seeds() -> None:
    """cma gets seed + 1 below 2³² − 1 (results of earlier runs are unchanged) and a value
    in its range 1 … 2³² − 1 for every other seed."""
    from balance_estimators.gains.optimizer import cma_seed

    assert [cma_seed(s) for s in (0, 7, 2**32 - 2)] == [1, 8, 2**32 - 1]
    assert all(1 <= cma_seed(s) <= 2**32 - 1 for s in (2**32 - 1, 2**32, 2**40 + 5, 2**70))

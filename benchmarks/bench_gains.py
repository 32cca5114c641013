"""Benchmark: generalized-gain throughput and time to solution (3D 5-link biped, section 6.3).

Prints, with medians over trials and a floor measured in the same run:

1. the floor: bare ``pin.crba`` calls per second on the same mechanism from Python;
2. gain evaluations per second -- all gains of one pose each (H̄0a, H̄aa, Gh(Δq̇a),
   Gh(ιa) and from them Gv, Gω, Gm, Go, Gg, each xy/xyz as in Table 5.1), batched
   (vectorised numpy), on 1 core and on 2 worker processes;
3. objective evaluations per second for the optimizer's workload (Go:xy, 2-norm);
4. time to solution of the baseline angular-momentum optimization (Go:xy, unweighted
   2-norm, mean over the default 512 Latin-hypercube key poses; DE on a 2-process pool,
   corner-seeded, stopped after 10 stalled generations, then polished), median wall time
   over ``--repeats`` runs (each with its own pool; the same seed, so the same search), next
   to its floor: the same evaluations × 512 poses as bare ``pin.crba`` calls at the rate of
   (1), split over the 2 processes.

Targets: ≥ 50,000 poses/s batched on 2 cores; ≤ 60 s to solution. ``--quick`` shrinks the
batches, trials and optimization budget. Usage:
``python benchmarks/bench_gains.py [--quick] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_estimators.gains._linalg import right_solve
from balance_estimators.gains.evaluate import make_objective
from balance_estimators.gains.families import Biped5Spatial
from balance_estimators.gains.generalized import generalized_gain, parse_gain
from balance_estimators.gains.hbar import hbar
from balance_estimators.gains.optimizer import optimize
from balance_estimators.gains.spatial import spatial_gain_matrix
from balance_estimators.gains.tree import impulse_terms

if str(Path(__file__).resolve().parent) not in sys.path:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)

FAMILY = Biped5Spatial()
GAINS = ("Gv", "Gw", "Gm", "Go", "Gg", "Gg_iota")
CHUNK = 1024


def all_gains(angles: NDArray[np.float64]) -> int:
    """Every gain matrix of every pose (in chunks of 1024 poses); returns the pose count."""
    tree = FAMILY.tree(FAMILY.nominal)
    for i in range(0, angles.shape[0], CHUNK):
        hb = hbar(impulse_terms(tree, angles[i : i + CHUNK]))
        Ghv = spatial_gain_matrix(hb)
        Ghi = right_solve(Ghv, hb.Haa)
        for name in GAINS:
            generalized_gain(hb, parse_gain(name, False), Ghv, Ghi)
    return int(angles.shape[0])


def _median_rate(fn: Callable[[], object], n: int, trials: int) -> float:
    rates = []
    for _ in range(trials):
        t0 = time.perf_counter()
        fn()
        rates.append(n / (time.perf_counter() - t0))
    return statistics.median(rates)


def main() -> None:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small batches and budget")
    parser.add_argument(
        "--repeats",
        type=_common.positive_int,
        default=3,
        help="optimization runs for the time to solution (median; default 3)",
    )
    args = parser.parse_args()
    n = 8192 if args.quick else 65536
    trials = 3 if args.quick else 7
    poses = FAMILY.key_poses("lhs", n, seed=1)
    angles = FAMILY.joint_angles(poses)

    mech = FAMILY.mechanism(FAMILY.nominal, virtual=False)
    model, data = mech.model, mech.model.createData()
    qs = [mech.configuration(a) for a in angles[: min(n, 20000)]]

    def crba_loop() -> None:
        for q in qs:
            pin.crba(model, data, q)

    crba = _median_rate(crba_loop, len(qs), trials)
    one = _median_rate(lambda: all_gains(angles), n, trials)
    halves = np.array_split(angles, 2)
    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(all_gains, halves))  # start and warm up the workers
        two = _median_rate(lambda: list(pool.map(all_gains, halves)), n, trials)
    obj = make_objective(FAMILY, poses[:512], "Go:xy", "2")
    per_obj = _median_rate(lambda: obj(FAMILY.nominal), 512, trials * 3)

    print(f"3D 5-link biped, {n} poses, gains {', '.join(GAINS)} + Gh (medians of {trials})")
    print(f"  floor: bare pin.crba from Python      {crba:12,.0f} calls/s (1 core)")
    print(f"  all gains batched, 1 core             {one:12,.0f} poses/s ({one / crba:.2f}x floor)")
    print(f"  all gains batched, 2 processes        {two:12,.0f} poses/s (target >= 50,000)")
    print(f"  objective Go:xy 2-norm, 512 poses     {per_obj:12,.0f} poses/s (1 core)")

    budget = (
        dict(max_generations=25, population=30)
        if args.quick
        else dict(max_generations=60, population=40)
    )
    times, evaluations = [], []
    for _ in range(args.repeats):  # the pool's start-up is part of the time to solution
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=2) as pool:
            res = optimize(FAMILY, poses=None, gain="Go:xy", norm="2", seed=0, executor=pool,
                           tol=1e-6, stall_generations=10, **budget)  # type: ignore[arg-type]  # fmt: skip
        times.append(time.perf_counter() - t0)
        evaluations.append(res.evaluations)
    elapsed = statistics.median(times)
    floor_s = statistics.median(evaluations) * 512 / crba / 2
    print("time to solution: Go:xy 2-norm, 512 LHS key poses, DE (corner-seeded) + polish, "
          f"2-process pool (median of {args.repeats})")  # fmt: skip
    print(f"  {elapsed:.1f} s (target <= 60 s; runs {min(times):.1f}–{max(times):.1f} s); "
          f"{res.generations} generations, {res.evaluations} evaluations, "
          f"J = {res.objective:.6g}; {res.message}")  # fmt: skip
    print(f"  floor: those evaluations x 512 poses as bare pin.crba calls on 2 processes: "
          f"{floor_s:.2f} s (the median is {elapsed / floor_s:.0f}x floor)")  # fmt: skip
    table_6_6 = np.array([3 / 4, 1 / 2, 1 / 4, 1 / 3, 3 / 4, 3 / 4, 1 / 4, 0, 0, 0])
    j_2d = make_objective(FAMILY, None, "Go:xy", "2")(table_6_6)
    print(f"  (the 2D optimum of Table 6.6, a local optimum here, scores J = {j_2d:.6g})")
    names = FAMILY.parameter_names
    print("  x = " + ", ".join(f"{k}={v:.4g}" for k, v in zip(names, res.parameters, strict=True)))


if __name__ == "__main__":
    main()

"""Benchmark of the estimator suite (all six balance points) against the Pinocchio floor.

For the bundled biped and humanoid it prints, from one run on the same machine:

* floor: ``pin.ccrba`` + ``pin.centerOfMass`` alone, median per state;
* suite: ``BalanceEstimator.estimate`` (ICP, DCM, FPE, 3D FPE, GFPE, SFPE), median per state;
* batch: ``BalanceEstimator.estimate_batch`` throughput, states/s, on 1 and 2 threads
  (wall clock, Pinocchio row by row plus the compiled kernel over all rows).

Per-state medians are over ``--repeats`` passes through ``--states`` distinct states (standing
keyframe + random velocities of 0.05–1 m/s or rad/s, single and double support), each pass
timing the whole set and dividing by its size. Targets: ≤ 50 µs (biped), ≤ 100 µs (humanoid).

Usage: ``python benchmarks/bench_estimators.py [--states 200] [--repeats 15] [--batch 5000]``.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
if str(ROOT / "benchmarks") not in sys.path:
    sys.path.insert(0, str(ROOT / "benchmarks"))

from balance_estimators.robot import Robot, load_robot, mujoco_to_pinocchio  # noqa: E402
from balance_estimators.suite import BalanceEstimator  # noqa: E402

TARGET_US = {"biped": 50.0, "humanoid": 100.0}
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)


def states(robot: Robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n states: the first keyframe with random velocities; contacts cycle DS, LS, RS."""
    mj = mujoco.MjModel.from_xml_path(str(robot.source))
    md = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, md, 0)
    rng = np.random.default_rng(seed)
    Q = np.zeros((n, robot.model.nq))
    V = np.zeros((n, robot.model.nv))
    for i in range(n):
        scale = rng.uniform(0.05, 1.0)
        s = mujoco_to_pinocchio(robot, md.qpos, rng.normal(scale=scale, size=mj.nv))
        Q[i], V[i] = s.q, s.v
    C = np.array([[True, True], [True, False], [False, True]] * (n // 3 + 1))[:n]
    return Q, V, C


def per_state_median(fn: Callable[[], None], n: int, repeats: int) -> float:
    """Median over passes of (pass CPU time / n), seconds.

    CPU time of this process (``time.process_time``), not wall time: the machine is shared, and
    waiting for a core is not a cost of the estimator."""
    fn()  # warm-up
    samples = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        samples.append((time.process_time() - t0) / n)
    return statistics.median(samples)


def bench(name: str, n_states: int, repeats: int, n_batch: int) -> dict[str, float]:
    """Figures for one bundled robot."""
    robot = load_robot(ROOT / "sim_bridge" / "models" / f"{name}.xml")
    suite = BalanceEstimator(robot)
    model, data = robot.model, robot.create_data()
    Q, V, C = states(robot, n_states, 0)
    rows = [(Q[i], V[i], (bool(C[i, 0]), bool(C[i, 1]))) for i in range(n_states)]

    def floor() -> None:
        for q, v, _ in rows:
            pin.ccrba(model, data, q, v)
            pin.centerOfMass(model, data, q)

    def full() -> None:
        for q, v, c in rows:
            suite.estimate(q, v, c)

    t_floor = per_state_median(floor, n_states, repeats)
    t_suite = per_state_median(full, n_states, repeats)
    QB, VB, CB = states(robot, n_batch, 1)
    rates = {}
    for workers in (1, 2):
        # warm-up: the serial and the parallel kernels are compiled (or loaded) separately;
        # a first parallel call compiling inside the timing read 826 states/s once
        suite.estimate_batch(QB[:10], VB[:10], CB[:10], workers=workers)
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()  # wall clock: the batch may use several cores
            suite.estimate_batch(QB, VB, CB, workers=workers)
            runs.append(n_batch / (time.perf_counter() - t0))
        rates[workers] = float(np.median(runs))
    return {
        "floor_us": t_floor * 1e6,
        "suite_us": t_suite * 1e6,
        "batch1_per_s": rates[1],
        "batch2_per_s": rates[2],
    }


def main() -> int:
    """Print the benchmark table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=_common.positive_int, default=200)
    ap.add_argument("--repeats", type=_common.positive_int, default=15)
    ap.add_argument("--batch", type=_common.positive_int, default=5000)
    args = ap.parse_args()
    print(
        f"{'robot':10s} {'floor µs':>9s} {'suite µs':>9s} {'ratio':>6s} {'target':>7s} "
        f"{'batch/s 1 thr':>14s} {'batch/s 2 thr':>14s}"
    )
    for name in ("biped", "humanoid"):
        r = bench(name, args.states, args.repeats, args.batch)
        print(
            f"{name:10s} {r['floor_us']:9.2f} {r['suite_us']:9.2f} "
            f"{r['suite_us'] / r['floor_us']:6.1f} {TARGET_US[name]:7.0f} "
            f"{r['batch1_per_s']:14.0f} {r['batch2_per_s']:14.0f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the offline bag analysis (``balance-analyze``) against its reading floor.

One long bag is recorded first (the standing biped under periodic small pushes from eight
directions, the sample bags' rates: states at 500 Hz, estimates at 100 Hz, markers at 25 Hz;
not timed). Then, medians over ``--repeats`` runs, in robot states per second:

* floor: reading + deserializing the bag alone (``load_recording``: MCAP chunks, zstd, CDR
  of /joint_states, /base_odom, /foot_contacts, /sim/push into aligned arrays);
* analysis: the whole ``analyze_bag`` without plots — the floor plus recomputing all six
  balance points of every state with the suite's batched path, push/foot/fall events and
  the per-push report — with 1 worker process and with 2 (target ≥ 20,000 states/s on 2
  cores).

Wall-clock time (the 2-worker figure needs it); the machine is shared, so the median of
several runs is reported together with the fastest. The CPU time of this process per state in
the 1-worker runs (median over the same runs) is printed too, nearly load-independent. A
worker is one core: BLAS/OpenMP pools are pinned to one thread per process
(``OPENBLAS_NUM_THREADS`` etc. = 1 unless set), and ``workers=1`` never starts numba's pool.
Exit status 0 only if the target is met.

Usage: ``python benchmarks/bench_analyze.py [--quick] [--seconds 60] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy: one core per worker (see the docstring)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
if str(ROOT / "benchmarks") not in sys.path:
    sys.path.insert(0, str(ROOT / "benchmarks"))

from balance_estimators.bags.analyze import AnalysisOptions, analyze_bag  # noqa: E402
from balance_estimators.bags.recording import load_recording  # noqa: E402
from balance_estimators.bags.simrecord import SimBagRecorder  # noqa: E402
from balance_estimators.robot import load_robot  # noqa: E402
from balance_estimators.suite import BalanceEstimator  # noqa: E402
from sim_bridge.sim import Simulation  # noqa: E402

TARGET = 20_000.0
"""Analysis throughput target, states/s on 2 cores."""

_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)


def record_bag(path: Path, seconds: float) -> int:
    """Record the benchmark bag; returns its number of states."""
    sim = Simulation("biped", keyframe="standing")
    estimator = BalanceEstimator(load_robot(sim.path))
    t = 0.5
    k = 0
    while t < seconds - 0.5:
        a = 2.0 * math.pi * k / 8.0
        sim.apply_push(
            "torso", [40.0 * math.cos(a), 40.0 * math.sin(a), 0.0], duration=0.1, start_time=t
        )
        t += 1.5
        k += 1
    with SimBagRecorder(path, sim, estimator, estimate_every=5, markers_every=4) as recorder:
        sim.run(seconds, callback=recorder, every=2)
    return len(load_recording(path))


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float, float]:
    """(median, minimum) wall time and median CPU time of this process of ``fn`` over
    ``repeats`` runs after one warm-up, s."""
    fn()
    samples, cpu = [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(samples), min(samples), statistics.median(cpu)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=_common.positive_float, default=60.0, help="simulated bag length, s"
    )
    parser.add_argument("--repeats", type=_common.positive_int, default=5)
    parser.add_argument("--quick", action="store_true", help="8 s bag, 3 repeats")
    args = parser.parse_args(argv)
    seconds, repeats = (8.0, 3) if args.quick else (args.seconds, args.repeats)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bench"
        n = record_bag(bag, seconds)
        size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
        print(f"bag: {n} states ({seconds:g} s at 500 Hz), {size:.1f} MB")
        if n == 0:
            print("no states recorded: nothing to analyze (a longer --seconds?)")
            return 1
        threads = ", ".join(
            f"{v}={os.environ[v]}"
            for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
        )
        print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}; {threads}")
        floor = timed(lambda: load_recording(bag), repeats)
        one = timed(lambda: analyze_bag(bag, AnalysisOptions(plots=False, workers=1)), repeats)
        two = timed(lambda: analyze_bag(bag, AnalysisOptions(plots=False, workers=2)), repeats)
        cpu = one[2]  # median CPU time of the 1-worker runs
    rows = [
        ("floor: read + deserialize", floor),
        ("analysis, 1 worker", one),
        ("analysis, 2 workers", two),
    ]
    print(f"{'':28} {'median states/s':>16} {'best states/s':>14} {'median s':>9}")
    for name, (med, best, _) in rows:
        print(f"{name:28} {n / med:16,.0f} {n / best:14,.0f} {med:9.3f}")
    print(
        f"analysis CPU time, 1 worker (median of {repeats}): {1e6 * cpu / n:.0f} µs/state "
        f"({n / cpu:,.0f} states per CPU-second; CPU/wall {cpu / one[0]:.2f}; load-independent)"
    )
    estimate_share = 1.0 - floor[0] / two[0]
    print(
        f"floor share of the 2-worker analysis: {100 * (1 - estimate_share):.0f} %; "
        f"target {TARGET:,.0f} states/s on 2 cores: "
        + ("met" if n / two[0] >= TARGET else "NOT met")
    )
    return 0 if n / two[0] >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())

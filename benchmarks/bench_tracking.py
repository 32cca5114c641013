"""Benchmark: one whole-body tracking tick on the biped, IK alone and IK + momentum QP.

The states and targets are those of a push recovery run first in lockstep (120 N for 0.1 s
from behind, 200 ticks of 5 ms through Push, Lift, Swing, Drop and Settle: single and double
support), replayed into fresh trackers.
Prints, as medians over trials, the time per `WholeBodyTracker.track` call for
``controller="ik"`` and ``controller="qp"``, the QP's own share, and the floor measured in the
same run: ``pin.crba`` on the same states (the QP needs it and ``nonLinearEffects``, the
centroidal map and the frame Jacobians once per tick). Each variant first makes one untimed
warm-up pass over the ticks (a tracker of its own). The control period is 5 ms, so a tick
must stay well below it.

    .venv/bin/python benchmarks/bench_tracking.py [--trials 5]
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import sys
import time
from pathlib import Path

import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "benchmarks"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures; returns 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=_common.positive_int, default=5)
    a = ap.parse_args(argv)

    from balance_estimators.control import momentum_qp
    from balance_estimators.gait import tracking
    from balance_estimators.gait.runner import Push, _geometry, run, scenario
    from balance_estimators.robot import load_robot
    from sim_bridge.sim import resolve_model

    path = resolve_model("biped")
    robot = load_robot(path)
    geometry = (_geometry(path, "left_foot"), _geometry(path, "right_foot"))
    rows: list[tuple] = []  # (q, targets, left, right, v) as the tracker got them
    track = tracking.WholeBodyTracker.track

    def recording(self, q, targets, left, right, v=None):
        rows.append((q.copy(), targets, left, right, None if v is None else v.copy()))
        return track(self, q, targets, left, right, v)

    tracking.WholeBodyTracker.track = recording  # type: ignore[method-assign]
    try:
        run(scenario(duration=1.0, pushes=[Push(0.2, (120.0, 0.0, 0.0))]))
    finally:
        tracking.WholeBodyTracker.track = track  # type: ignore[method-assign]
    WholeBodyTracker = tracking.WholeBodyTracker
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{len(rows)} ticks of a push recovery, {a.trials} trials after a warm-up pass, medians")

    def per_tick(controller: str) -> tuple[float, float]:
        tracker = WholeBodyTracker(robot, *geometry, controller=controller)
        qp_time = [0.0]
        solve = momentum_qp.MomentumQP.solve

        def timed(self, q, v, targets):
            t0 = time.perf_counter()
            out = solve(self, q, v, targets)
            qp_time[0] += time.perf_counter() - t0
            return out

        momentum_qp.MomentumQP.solve = timed  # type: ignore[method-assign]
        try:
            tracker.reset(rows[0][0])
            t0 = time.perf_counter()
            for q, targets, left, right, v in rows:
                tracker.track(q, targets, left, right, v)
            total = time.perf_counter() - t0
        finally:
            momentum_qp.MomentumQP.solve = solve  # type: ignore[method-assign]
        return total / len(rows), qp_time[0] / len(rows)

    data = robot.model.createData()

    def crba() -> float:
        t0 = time.perf_counter()
        for q, *_ in rows:
            pin.crba(robot.model, data, q)
        return (time.perf_counter() - t0) / len(rows)

    for controller in ("ik", "qp"):  # warm-up passes (first calls, caches), not timed
        per_tick(controller)
    crba()
    ik = statistics.median(per_tick("ik")[0] for _ in range(a.trials))
    qp_runs = [per_tick("qp") for _ in range(a.trials)]
    qp_total = statistics.median(r[0] for r in qp_runs)
    qp_solve = statistics.median(r[1] for r in qp_runs)
    floor = statistics.median(crba() for _ in range(a.trials))
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(f"{'variant':<34} {'us/tick':>9} {'x floor':>8}")
    print(f"{'pin.crba (floor)':<34} {floor * 1e6:9.1f} {1.0:8.1f}")
    print(f"{'track, controller=ik':<34} {ik * 1e6:9.1f} {ik / floor:8.1f}")
    print(f"{'track, controller=qp':<34} {qp_total * 1e6:9.1f} {qp_total / floor:8.1f}")
    print(f"{'  of which MomentumQP.solve':<34} {qp_solve * 1e6:9.1f} {qp_solve / floor:8.1f}")
    print(f"control period 5000 us: qp tick uses {qp_total / 0.005:.0%} of it")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

#!/usr/bin/env python3
"""Walking robustness over a sweep of commanded speeds (in-process lockstep runner).

One walking run at a single speed is a poor judge of a gait change: measured 2026-12-13, a
run at 0.15 m/s walked 6.6 s while 0.153 m/s fell at 2.5 s. This script walks the bundled
biped at each speed of a sweep (cmd_vel from 0.5 s, in parallel worker processes) and prints,
per speed, the time of the fall (or "up"), the steps and the distance, then the mean time to
fall over the sweep (a survived run counts as its full duration) — the figure to compare.

    .venv/bin/python scripts/walk_sweep.py                      # 19 speeds 0.08-0.30 m/s, 10 s each
    .venv/bin/python scripts/walk_sweep.py --speeds 0.1,0.15,0.2 --duration 6 --workers 2
    .venv/bin/python scripts/walk_sweep.py --gait '{"lift_height": 0.035}'   # GaitParameters overrides
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

START = 0.5  # s, walking command starts


def walk(
    speed: float,
    duration: float,
    gait: dict[str, Any],
    ik: dict[str, Any],
    controller: str = "qp",
    qp: dict[str, Any] | None = None,
    swing_leg: str = "moving",
    walking_swing_leg: str = "lateral,sfpe=locked",  # suite.WALKING_SWING_LEG
) -> dict[str, Any]:
    """One walking run: speed [m/s] → fall time [s] or None, steps, distance [m]."""
    from balance_estimators.gait.runner import run, scenario

    r = run(
        scenario(
            duration=duration,
            cmd_vel=((START, speed, 0.0),),
            gait=gait,
            ik=ik,
            controller=controller,
            qp=qp,
            swing_leg=swing_leg,
            walking_swing_leg=walking_swing_leg,
        )
    )
    return {
        "speed": speed,
        "fell_at": r.fell_at,
        "steps": r.steps_taken,
        "distance": r.distance_travelled(),
    }


def main(argv: list[str] | None = None) -> int:
    from balance_estimators.suite import SWING_LEG_MODELS, WALKING_SWING_LEG, swing_leg_arg

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--speeds", default="", help="comma-separated speeds [m/s] (default 19 from 0.08 to 0.30)"
    )
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time per run [s]")
    ap.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--gait", default="{}", help="GaitParameters overrides as JSON")
    ap.add_argument("--ik", default="{}", help="IkParameters overrides as JSON")
    ap.add_argument("--controller", choices=("ik", "qp"), default="qp", help="whole-body tracking")
    ap.add_argument("--qp", default="{}", help="QpParameters overrides as JSON")
    ap.add_argument(
        "--swing-leg",
        choices=SWING_LEG_MODELS,
        default="moving",
        help="the momentum the balance points see in single support (EstimatorConfig.swing_leg)",
    )
    ap.add_argument(
        "--walking-swing-leg",
        type=swing_leg_arg,
        default=WALKING_SWING_LEG,
        help="the swing-leg model of the points the gait uses while walking, optionally per "
        f"estimator ('<model>,<estimator>=<model>...'; default {WALKING_SWING_LEG!r}; "
        "'' = --swing-leg)",
    )
    a = ap.parse_args(argv)
    if a.speeds:
        speeds = [float(v) for v in a.speeds.split(",")]
    else:
        speeds = [round(0.08 + i * (0.30 - 0.08) / 18, 4) for i in range(19)]
    gait, ik, qp = json.loads(a.gait), json.loads(a.ik), json.loads(a.qp)
    n = len(speeds)
    with ProcessPoolExecutor(max_workers=a.workers) as pool:
        rows = list(
            pool.map(
                walk,
                speeds,
                [a.duration] * n,
                [gait] * n,
                [ik] * n,
                [a.controller] * n,
                [qp] * n,
                [a.swing_leg] * n,
                [a.walking_swing_leg] * n,
            )
        )
    times = []
    print(f"{'speed m/s':>9}  {'fell at s':>9}  {'steps':>5}  {'distance m':>10}")
    for r in rows:
        t = a.duration if r["fell_at"] is None else float(r["fell_at"])
        times.append(t)
        fell = "up" if r["fell_at"] is None else f"{r['fell_at']:.2f}"
        print(f"{r['speed']:9.3f}  {fell:>9}  {r['steps']:5d}  {r['distance']:10.2f}")
    up = sum(r["fell_at"] is None for r in rows)
    print(
        f"mean time to fall {statistics.mean(times):.2f} s over {len(rows)} speeds ({up} walked the full {a.duration:g} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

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
import math
import os
import statistics
import sys
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

from balance_estimators.cli_types import json_object, positive_float, positive_int

START = 0.5  # s, walking command starts


def _speeds(text: str) -> list[float] | None:
    """argparse type of --speeds: comma-separated finite speeds [m/s] ("" = the default
    sweep, as before the check)."""
    if not text.strip():
        return None
    try:
        speeds = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in speeds):
        raise argparse.ArgumentTypeError(f"expected finite speeds, got {text!r}")
    return speeds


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
        "--speeds",
        type=_speeds,
        default=None,
        help="comma-separated speeds [m/s] (default 19 from 0.08 to 0.30)",
    )
    ap.add_argument(
        "--duration", type=positive_float, default=10.0, help="simulated time per run [s]"
    )
    ap.add_argument("--workers", type=positive_int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--gait", type=json_object, default={}, help="GaitParameters overrides as JSON")
    ap.add_argument("--ik", type=json_object, default={}, help="IkParameters overrides as JSON")
    ap.add_argument("--controller", choices=("ik", "qp"), default="qp", help="whole-body tracking")
    ap.add_argument("--qp", type=json_object, default={}, help="QpParameters overrides as JSON")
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
    if a.speeds is not None:
        speeds = a.speeds
    else:
        speeds = [round(0.08 + i * (0.30 - 0.08) / 18, 4) for i in range(19)]
    gait, ik, qp = a.gait, a.ik, a.qp
    # One future per speed: a run that raises (or a worker that dies) costs that speed only.
    rows: list[dict[str, Any] | BaseException] = []
    with ProcessPoolExecutor(max_workers=a.workers) as pool:
        futures: list[Future[dict[str, Any]]] = [
            pool.submit(
                walk,
                speed,
                a.duration,
                gait,
                ik,
                a.controller,
                qp,
                a.swing_leg,
                a.walking_swing_leg,
            )
            for speed in speeds
        ]
        for future in futures:
            try:
                rows.append(future.result())
            except Exception as exc:  # reported per speed below
                rows.append(exc)
    times = []
    print(f"{'speed m/s':>9}  {'fell at s':>9}  {'steps':>5}  {'distance m':>10}")
    failed: list[float] = []
    for speed, r in zip(speeds, rows, strict=True):
        if isinstance(r, BaseException):
            failed.append(speed)
            print(f"{speed:9.3f}  error: {type(r).__name__}: {r}")
            continue
        t = a.duration if r["fell_at"] is None else float(r["fell_at"])
        times.append(t)
        fell = "up" if r["fell_at"] is None else f"{r['fell_at']:.2f}"
        print(f"{r['speed']:9.3f}  {fell:>9}  {r['steps']:5d}  {r['distance']:10.2f}")
    done = [r for r in rows if not isinstance(r, BaseException)]
    up = sum(r["fell_at"] is None for r in done)
    if times:
        print(
            f"mean time to fall {statistics.mean(times):.2f} s over {len(done)} speeds ({up} walked the full {a.duration:g} s)"
        )
    if failed:
        print(
            f"{len(failed)} of {len(speeds)} runs failed (speeds {', '.join(f'{v:g}' for v in failed)})",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

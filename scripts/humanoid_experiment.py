#!/usr/bin/env python3
"""Thesis sections 4.2–4.3 on the bundled humanoid: sweep pelvis disturbances, compare references.

For each controller — COM-based momentum reference (Fig. 4.6a) and SFPE-based (Fig. 4.6b),
each without and with SFPE-based stepping — and each pelvis velocity disturbance Δv along +x,
one lockstep run of `balance_estimators.gait.humanoid_experiment.run_disturbance`. Prints a
table (when each balance point first left the support polygon / first flagged a step, whether
a step was taken, whether the robot survived 3 s), the largest Δv each controller survives,
and writes into ``--out`` (default ``out/humanoid_experiment``, gitignored):

* ``summary.json``: every run's outcome and estimator events, the thresholds;
* ``fig4_7_<ref>_<dv>.png``: balance points' x over time with the stance foot's toe, heel and
  ankle lines (and the landed foot's, after a step), like Figs. 4.7–4.8;
* ``fig4_9_<dv>.png``: measured linear momentum m v_C,x and the reference m v̄_C,x of both
  controllers over time, like Fig. 4.9.

Usage::

    .venv/bin/python scripts/humanoid_experiment.py
    .venv/bin/python scripts/humanoid_experiment.py --disturbances 0.3 0.42 0.44 0.6 --workers 2
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from balance_estimators.gait.humanoid_experiment import (
    ESTIMATORS,
    ExperimentConfig,
    ExperimentRun,
    largest_survived,
    run_disturbance,
)

ROOT = Path(__file__).resolve().parents[1]
CONTROLLERS: tuple[tuple[str, bool], ...] = (
    ("com", False),
    ("sfpe", False),
    ("com", True),
    ("sfpe", True),
)
_STYLE = {
    "icp": ("tab:blue", "-"),
    "dcm": ("tab:cyan", ":"),
    "fpe3d": ("tab:orange", "--"),
    "gfpe": ("tab:green", "-."),
    "sfpe": ("tab:red", "-"),
}


def _label(reference: str, stepping: bool) -> str:
    return f"{reference}{'+step' if stepping else ''}"


def _one(args: tuple[float, str, bool, float, str]) -> ExperimentRun:
    dv, reference, stepping, duration, controller = args
    cfg = ExperimentConfig(
        reference=reference,  # type: ignore[arg-type]
        stepping=stepping,
        duration=duration,
        controller=controller,
    )
    return run_disturbance(dv, cfg)


def _fmt(t: float | None) -> str:
    return "  -  " if t is None else f"{t:5.2f}"


def _row(r: ExperimentRun) -> str:
    ev = r.events
    cells = " ".join(
        f"{_fmt(ev[n].first_outside)}/{_fmt(ev[n].first_step_needed)}"
        for n in ("icp", "fpe3d", "gfpe", "sfpe")
    )
    step = "-" if r.touchdown_time is None else f"{r.touchdown_time:.2f}"
    fell = "-" if r.fell_at is None else f"{r.fell_at:.2f}"
    return (
        f"{_label(r.config.reference, r.config.stepping):9s} {r.disturbance:5.2f} "
        f"{r.com_velocity0[0]:5.2f} {cells} {step:>6s} {fell:>6s} "
        f"{'yes' if r.survived else 'no':>4s}"
    )


def _run_json(r: ExperimentRun) -> dict[str, Any]:
    return {
        "reference": r.config.reference,
        "stepping": r.config.stepping,
        "disturbance_mps": r.disturbance,
        "com_velocity0_mps": r.com_velocity0.tolist(),
        "survived": r.survived,
        "recovered": r.recovered,
        "fell_at_s": r.fell_at,
        "step_time_s": r.step_time,
        "touchdown_time_s": r.touchdown_time,
        "step_target_m": None if r.step_target is None else r.step_target.tolist(),
        "final_com_speed_mps": r.final_com_speed,
        "events": {
            n: {
                "first_outside_s": e.first_outside,
                "first_step_needed_s": e.first_step_needed,
                "first_persistent_step_s": e.first_persistent_step,
                "fraction_outside": e.fraction_outside,
                "outside_at_end": e.outside_at_end,
            }
            for n, e in r.events.items()
        },
    }


def plot_points(r: ExperimentRun, path: Path) -> Path:
    """Fig. 4.7/4.8-style plot: balance points' x over time with the feet's x extents."""
    fig, ax = plt.subplots(figsize=(8, 5))
    for name in ESTIMATORS:
        colour, ls = _STYLE[name]
        ax.plot(r.time, r.points[name][:, 0], color=colour, ls=ls, lw=1.2, label=name.upper())
    ax.plot(r.time, r.com[:, 0], color="k", lw=0.8, label="COM (G)")
    toe, heel = float(r.stance_sole[:, 0].max()), float(r.stance_sole[:, 0].min())
    ax.axhline(r.stance_ankle[0], color="tab:blue", lw=0.6)
    ax.axhline(toe, color="tab:blue", ls="--", lw=0.8)
    ax.axhline(heel, color="tab:blue", ls="--", lw=0.8)
    if r.swing_sole is not None and r.touchdown_time is not None and r.swing_ankle is not None:
        t0, t1 = r.touchdown_time, float(r.time[-1])
        for x in (float(r.swing_sole[:, 0].max()), float(r.swing_sole[:, 0].min())):
            ax.hlines(x, t0, t1, color="tab:red", ls="--", lw=0.8)
        ax.hlines(float(r.swing_ankle[0]), t0, t1, color="tab:red", lw=0.6)
    if r.fell_at is not None:
        ax.axvline(r.fell_at, color="k", lw=1.5)
    ax.set_xlabel("time after the disturbance [s]")
    ax.set_ylabel("x [m]")
    ax.set_ylim(-0.3, 1.0)
    step = "" if r.touchdown_time is None else f", step at {r.touchdown_time:.2f} s"
    ax.set_title(
        f"Δv = {r.disturbance:.2f} m/s, {_label(r.config.reference, r.config.stepping)} "
        f"reference: {'survived' if r.survived else 'fell'}{step}"
    )
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_momentum(runs: Sequence[ExperimentRun], path: Path) -> Path:
    """Fig. 4.9-style plot: measured and reference linear momentum along x over time."""
    fig, axes = plt.subplots(1, len(runs), figsize=(5 * len(runs), 4), sharey=True, squeeze=False)
    for ax, r in zip(axes[0], runs, strict=True):
        ax.plot(r.time, r.momentum[:, 0], color="k", label="l_C,x = m v_C,x")
        ax.plot(r.time, r.momentum_reference[:, 0], color="tab:red", label="reference m v̄_C,x")
        ax.axhline(0.0, color="0.6", lw=0.5)
        if r.fell_at is not None:
            ax.axvline(r.fell_at, color="k", lw=1.5)
        ax.set_title(
            f"{_label(r.config.reference, r.config.stepping)}, Δv = {r.disturbance:.2f} m/s: "
            f"{'survived' if r.survived else 'fell'}"
        )
        ax.set_xlabel("time after the disturbance [s]")
    axes[0][0].set_ylabel("linear momentum [kg·m/s]")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweep, print the table, write JSON and plots; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--disturbances",
        type=float,
        nargs="+",
        default=[0.1, 0.2, 0.3, 0.35, 0.4, 0.42, 0.43, 0.44, 0.45, 0.46, 0.5, 0.6, 0.7, 0.8],
        help="pelvis Δv along +x [m/s]",
    )
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s]")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "humanoid_experiment")
    ap.add_argument("--workers", type=int, default=1, help="worker processes")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument(
        "--controller",
        choices=("ik", "qp"),
        default="ik",
        help="ik: COM velocity through the IK on the PD servos; qp: the momentum reference "
        "as the cost of the torque-level momentum QP (as in the thesis)",
    )
    a = ap.parse_args(argv)
    tasks = [
        (dv, ref, step, a.duration, a.controller)
        for ref, step in CONTROLLERS
        for dv in a.disturbances
    ]
    if a.workers > 1:
        with ProcessPoolExecutor(a.workers) as ex:
            runs = list(ex.map(_one, tasks))
    else:
        runs = [_one(t) for t in tasks]
    print(
        "controller   Δv  vC0x  first outside / first step_needed [s]: "
        "ICP          3D FPE       GFPE         SFPE       touchdown  fell  survived"
    )
    for r in runs:
        print(_row(r))
    thresholds: dict[str, float | None] = {}
    for ref, step in CONTROLLERS:
        mine = [r for r in runs if r.config.reference == ref and r.config.stepping == step]
        thresholds[_label(ref, step)] = largest_survived(mine)
    print("\nlargest Δv survived (all smaller ones survived too) [m/s]:")
    for k, v in thresholds.items():
        print(f"  {k:9s} {'none' if v is None else f'{v:.2f}'}")
    a.out.mkdir(parents=True, exist_ok=True)
    summary = {
        "model": runs[0].config.model if runs else None,
        "mass_kg": runs[0].mass if runs else None,
        "gain_K_per_s": runs[0].config.gain if runs else None,
        "duration_s": a.duration,
        "thresholds_mps": thresholds,
        "runs": [_run_json(r) for r in runs],
    }
    (a.out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    if not a.no_plots:
        for r in runs:
            name = f"fig4_7_{_label(r.config.reference, r.config.stepping)}_{r.disturbance:.2f}"
            plot_points(r, a.out / f"{name}.png")
        for dv in a.disturbances:
            pair = [r for r in runs if r.disturbance == dv and not r.config.stepping]
            plot_momentum(pair, a.out / f"fig4_9_{dv:.2f}.png")
    print(f"\nwrote {a.out / 'summary.json'} and plots")
    return 0


if __name__ == "__main__":
    sys.exit(main())

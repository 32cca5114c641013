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

A run that raises is logged on stderr and recorded in ``summary.json`` with its error (a
controller's threshold then counts only its runs below that Δv); the other runs are still
made, written and plotted, and the exit status is 1. Bad arguments are usage errors (exit
status 2) before anything runs.

Usage::

    .venv/bin/python scripts/humanoid_experiment.py
    .venv/bin/python scripts/humanoid_experiment.py --disturbances 0.3 0.42 0.44 0.6 --workers 2
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from balance_estimators.errors import BalanceError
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


Task = tuple[float, str, bool, float, str]


class FailedRun(NamedTuple):
    """A run that raised: which one and the error (``Type: message``)."""

    disturbance: float
    reference: str
    stepping: bool
    error: str


def _failed(task: Task, exc: BaseException) -> FailedRun:
    dv, reference, stepping, _, _ = task
    failed = FailedRun(dv, reference, stepping, f"{type(exc).__name__}: {exc}")
    print(
        f"run {_label(reference, stepping)} Δv = {dv:g} m/s failed: {failed.error}",
        file=sys.stderr,
    )
    return failed


def _run_all(tasks: Sequence[Task], workers: int) -> list[ExperimentRun | FailedRun]:
    """Every task's run, in order; a run that raises is logged and kept as a FailedRun."""
    out: list[ExperimentRun | FailedRun] = []
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            futures = [ex.submit(_one, t) for t in tasks]
            for t, fut in zip(tasks, futures, strict=True):
                try:
                    out.append(fut.result())
                except Exception as exc:  # one run must not lose the sweep
                    out.append(_failed(t, exc))
    else:
        for t in tasks:
            try:
                out.append(_one(t))
            except Exception as exc:  # one run must not lose the sweep
                out.append(_failed(t, exc))
    return out


def _failed_json(f: FailedRun) -> dict[str, Any]:
    return {
        "reference": f.reference,
        "stepping": f.stepping,
        "disturbance_mps": f.disturbance,
        "error": f.error,
    }


def _parse(ap: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace:
    """The arguments; ap.error (exit status 2) unless they make a valid sweep."""
    a = ap.parse_args(argv)
    bad = [dv for dv in a.disturbances if not (math.isfinite(dv) and dv >= 0.0)]
    if bad:
        ap.error(f"--disturbances must be finite pelvis velocities Δv ≥ 0 m/s; got {bad}")
    if not (math.isfinite(a.duration) and a.duration > 0.0):
        ap.error(f"--duration must be a finite simulated time > 0 s; got {a.duration}")
    if a.workers < 1:
        ap.error(f"--workers must be ≥ 1 (1: in this process); got {a.workers}")
    try:
        ExperimentConfig(duration=a.duration, controller=a.controller)
    except BalanceError as exc:
        ap.error(str(exc))
    return a


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweep, print the table, write JSON and plots; returns the exit status (1 when a
    run or a plot failed: the others are still run, written and plotted)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--disturbances",
        type=float,
        nargs="+",
        default=[0.1, 0.2, 0.3, 0.35, 0.4, 0.42, 0.43, 0.44, 0.45, 0.46, 0.5, 0.6, 0.7, 0.8],
        help="pelvis Δv along +x [m/s] (finite, ≥ 0)",
    )
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time per run [s] (> 0)")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "humanoid_experiment")
    ap.add_argument("--workers", type=int, default=1, help="worker processes (≥ 1)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument(
        "--controller",
        choices=("ik", "qp"),
        default="ik",
        help="ik: COM velocity through the IK on the PD servos; qp: the momentum reference "
        "as the cost of the torque-level momentum QP (as in the thesis)",
    )
    a = _parse(ap, argv)
    tasks: list[Task] = [
        (dv, ref, step, a.duration, a.controller)
        for ref, step in CONTROLLERS
        for dv in a.disturbances
    ]
    outcomes = _run_all(tasks, a.workers)
    runs = [r for r in outcomes if isinstance(r, ExperimentRun)]
    failures = [r for r in outcomes if isinstance(r, FailedRun)]
    print(
        "controller   Δv  vC0x  first outside / first step_needed [s]: "
        "ICP          3D FPE       GFPE         SFPE       touchdown  fell  survived"
    )
    for o in outcomes:
        if isinstance(o, ExperimentRun):
            print(_row(o))
        else:
            print(f"{_label(o.reference, o.stepping):9s} {o.disturbance:5.2f} failed: {o.error}")
    thresholds: dict[str, float | None] = {}
    cut_at: dict[str, float] = {}
    for ref, step in CONTROLLERS:
        label = _label(ref, step)
        # A failed run's outcome is unknown: the threshold counts the runs below it only.
        cut = min(
            (f.disturbance for f in failures if f.reference == ref and f.stepping == step),
            default=math.inf,
        )
        mine = [
            r
            for r in runs
            if r.config.reference == ref and r.config.stepping == step and r.disturbance < cut
        ]
        thresholds[label] = largest_survived(mine)
        if math.isfinite(cut):
            cut_at[label] = cut
    print("\nlargest Δv survived (all smaller ones survived too) [m/s]:")
    for k, v in thresholds.items():
        note = f"  (the run at {cut_at[k]:g} failed: runs below it only)" if k in cut_at else ""
        print(f"  {k:9s} {'none' if v is None else f'{v:.2f}'}{note}")
    a.out.mkdir(parents=True, exist_ok=True)
    summary = {
        "model": runs[0].config.model if runs else ExperimentConfig().model,
        "mass_kg": runs[0].mass if runs else None,
        "gain_K_per_s": runs[0].config.gain if runs else ExperimentConfig().gain,
        "duration_s": a.duration,
        "thresholds_mps": thresholds,
        "thresholds_cut_by_failed_run_mps": cut_at,
        "failed_runs": len(failures),
        "runs": [
            {**_run_json(o), "error": None} if isinstance(o, ExperimentRun) else _failed_json(o)
            for o in outcomes
        ],
    }
    (a.out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    plot_errors = [] if a.no_plots else _plot_all(runs, a.disturbances, a.out)
    for e in plot_errors:
        print(e, file=sys.stderr)
    plots = "" if a.no_plots else " and the plots"
    print(f"\nwrote {a.out / 'summary.json'}{plots}")
    if failures or plot_errors:
        print(
            f"{len(failures)} of {len(outcomes)} runs failed (recorded with their errors in "
            f"summary.json, no plot), {len(plot_errors)} plots could not be made",
            file=sys.stderr,
        )
        return 1
    return 0


def _plot_all(runs: Sequence[ExperimentRun], disturbances: Sequence[float], out: Path) -> list[str]:
    """The Fig. 4.7 plot of every run and the Fig. 4.9 plot of every Δv with a run without
    stepping; returns what could not be plotted and why."""
    errors: list[str] = []
    for r in runs:
        name = f"fig4_7_{_label(r.config.reference, r.config.stepping)}_{r.disturbance:.2f}"
        try:
            plot_points(r, out / f"{name}.png")
        except Exception as exc:  # write the other plots
            errors.append(f"could not plot {name}.png: {type(exc).__name__}: {exc}")
    for dv in dict.fromkeys(disturbances):
        pair = [r for r in runs if r.disturbance == dv and not r.config.stepping]
        name = f"fig4_9_{dv:.2f}.png"
        if not pair:
            errors.append(f"no {name}: no run without stepping at Δv = {dv:g} m/s completed")
            continue
        try:
            plot_momentum(pair, out / name)
        except Exception as exc:  # write the other plots
            errors.append(f"could not plot {name}: {type(exc).__name__}: {exc}")
    return errors


if __name__ == "__main__":
    sys.exit(main())

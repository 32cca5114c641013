"""Push campaign: the largest impulse the closed loop survives, per direction and reference.

A grid of pushes (thesis section 3.3: 0.1 s at the centre of the torso) in ``directions``
evenly spaced horizontal directions (0° = from behind, pushing +x; 90° = pushing +y, to the
left) with increasing impulse J, applied

* ``standing``: at t = 0.3 s while standing still, and
* ``walking``: at the first Swing entry after t = ``walk_push_after`` (1 s by default: the
  first step of the walk from standing, which falls out of a 1.5 s lean; later times push
  during steady walking) while walking at ``walk_speed`` (commanded from t = 0.3 s);
  ``walk_swing_foot`` ("left" / "right") pushes at the first Swing of that foot instead, so
  that a grid pushes in one phase of the gait whatever the push time; ``walk_push_delay``
  starts the push that long after the Swing entry (0.06 s at 0.1 m/s: in Drop, the foot
  about to land); ``walk_lateral_speed`` adds a sideways command (cmd_vel linear y: with
  ``walk_speed`` 0, walking to the left),

for each stepping reference (``sfpe``, ``fpe3d``, ``icp``) and for leaning only (``lean``,
stepping disabled). One task = one (condition, reference, direction) series, run with
increasing J until the first fall. The largest survived impulse is reported in N·s and as
the COM velocity change Δv = J / m [m/s]. With ``--full-grid`` every impulse is tried
whatever happened at the smaller ones, and the survived and at-rest counts over the grid are
reported too: single runs flip near a threshold (a direction survives 13 N·s, falls at 11),
so over many cells the counts compare two controllers better than the first falls do.
Every run's worst landing error (a sole at touchdown from where the gait sent it) is kept,
and the summary gives the worst over each reference's runs.

Tasks run through a `concurrent.futures.Executor`: a `ProcessPoolExecutor` by default, a
thread pool, or a Dask ``distributed`` cluster (``--executor dask``, ``--scheduler`` address;
a local cluster when omitted). Results: ``campaign.json`` and a polar plot ``campaign.png``.
Bad arguments (including ``--gait`` / ``--qp`` overrides the parameters refuse) are usage
errors before any series runs; a series that raises is kept in the JSON with its error
(counted as 0 N·s), printed on stderr with it, and makes the exit status 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import (
    Executor,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    as_completed,
)
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult

__all__ = ["CampaignTask", "SeriesResult", "main", "run_series", "summarize", "tasks_for"]

REFERENCES = ("sfpe", "fpe3d", "icp", "lean")
CONDITIONS = ("standing", "walking")
PUSH_DURATION = 0.1


@dataclass(frozen=True)
class CampaignTask:
    """One series: a condition, a reference ("lean" = stepping off) and a direction [deg]."""

    condition: str
    reference: str
    direction_deg: float
    impulses: tuple[float, ...]
    duration: float = 2.5
    walk_speed: float = 0.15
    model: str = "biped"
    walk_push_after: float = 1.0
    full_grid: bool = False
    controller: str = "qp"
    gait: tuple[tuple[str, Any], ...] = ()
    qp: tuple[tuple[str, Any], ...] = ()
    walk_swing_foot: str = "any"
    walk_lateral_speed: float = 0.0
    walk_push_delay: float = 0.0
    swing_leg: str = "moving"
    walking_swing_leg: str = "lateral,sfpe=locked"  # = suite.WALKING_SWING_LEG (no import here)


@dataclass(frozen=True)
class SeriesResult:
    """Outcome of one series.

    Attributes:
        task: the series.
        survived: per impulse tried, in order (the series stops at the first fall unless
            the task is ``full_grid``).
        steps: steps taken per impulse tried.
        at_rest: per impulse tried, whether the run came to rest (`RunResult.came_to_rest`:
            ended standing at rest, or stepping back to the reset stance, which the
            machine starts only after standing at rest).
        pushed_at: per impulse tried, when the push started [s] (None: never applied — a
            walking run that did not reach a Swing after ``walk_push_after``).
        pushed_swing_foot: per impulse tried, the foot swinging when the push started
            ("left", "right"; None: standing, or never applied).
        max_landing_error: per impulse tried, the largest distance of a sole at touchdown
            from where the foot was sent [m] (`RunResult.landing_errors`; None: no step).
        largest_survived: largest J [N·s] survived before the first fall (0 if none).
        error: the exception text if the series could not run (then it counts as 0).
    """

    task: CampaignTask
    survived: tuple[bool, ...]
    steps: tuple[int, ...]
    largest_survived: float
    error: str | None = None
    at_rest: tuple[bool, ...] = ()
    pushed_at: tuple[float | None, ...] = ()
    pushed_swing_foot: tuple[str | None, ...] = ()
    max_landing_error: tuple[float | None, ...] = ()


def tasks_for(
    impulses: Sequence[float],
    directions: int = 8,
    references: Sequence[str] = REFERENCES,
    conditions: Sequence[str] = CONDITIONS,
    duration: float = 2.5,
    walk_speed: float = 0.15,
    full_grid: bool = False,
    controller: str = "qp",
    gait: dict[str, Any] | None = None,
    qp: dict[str, Any] | None = None,
    walk_push_after: float = 1.0,
    walk_swing_foot: str = "any",
    walk_lateral_speed: float = 0.0,
    walk_push_delay: float = 0.0,
    swing_leg: str = "moving",
    walking_swing_leg: str = "lateral,sfpe=locked",
    model: str = "biped",
) -> list[CampaignTask]:
    """The grid of series (impulses sorted increasing) on ``model`` (bundled name or MJCF)."""
    js = tuple(sorted(float(j) for j in impulses))
    return [
        CampaignTask(
            c,
            r,
            360.0 * k / directions,
            js,
            duration,
            walk_speed,
            model=model,
            full_grid=full_grid,
            walk_push_after=walk_push_after,
            controller=controller,
            gait=tuple(sorted((gait or {}).items())),
            qp=tuple(sorted((qp or {}).items())),
            walk_swing_foot=walk_swing_foot,
            walk_lateral_speed=walk_lateral_speed,
            walk_push_delay=walk_push_delay,
            swing_leg=swing_leg,
            walking_swing_leg=walking_swing_leg,
        )
        for c in conditions
        for r in references
        for k in range(directions)
    ]


def run_series(task: CampaignTask) -> SeriesResult:
    """Run one series with increasing impulse until the first fall (in this process)."""
    from balance_estimators.errors import SimError
    from balance_estimators.gait.runner import Push, run, scenario
    from balance_estimators.gait.state_machine import landing_distances
    from sim_bridge.sim import Simulation

    sim = Simulation(task.model, keyframe="standing", viewer=False)
    a = math.radians(task.direction_deg)
    survived: list[bool] = []
    steps: list[int] = []
    at_rest: list[bool] = []
    pushed_at: list[float | None] = []
    pushed_swing: list[str | None] = []
    landing: list[float | None] = []
    best = 0.0
    reference, stepping = _series_reference(task.reference)
    for J in task.impulses:
        F = J / PUSH_DURATION
        force = (F * math.cos(a), F * math.sin(a), 0.0)
        if task.condition == "standing":
            pushes = [Push(0.3, force, PUSH_DURATION)]
            cmd: tuple[tuple[float, float, float], ...] = ()
            duration = task.duration
        else:
            pushes = [
                Push(
                    task.walk_push_after,
                    force,
                    PUSH_DURATION,
                    during="swing",
                    swing_foot=task.walk_swing_foot,
                    delay=task.walk_push_delay,
                )
            ]
            cmd = ((0.3, task.walk_speed, task.walk_lateral_speed),)
            duration = task.duration + task.walk_push_after
        try:
            r = run(
                scenario(
                    duration=duration,
                    pushes=pushes,
                    cmd_vel=cmd,
                    reference=reference,
                    stepping=stepping,
                    model=task.model,
                    controller=task.controller,
                    swing_leg=task.swing_leg,
                    walking_swing_leg=task.walking_swing_leg,
                    # Walking, the gait steps onto walk_reference; the series compares
                    # references, so the walking one follows the tested one.
                    gait={"walk_reference": reference, **dict(task.gait)},
                    qp=dict(task.qp),
                ),
                sim,
            )
        except SimError as exc:  # MuJoCo went unstable under this push: its fall, said so
            if sim.failure is None:  # not an instability (a push the simulation refused)
                raise
            print(f"{task.condition} {task.reference} {task.direction_deg:g}° {J:g} N·s: "
                  f"counted as a fall: {exc}", file=sys.stderr)  # fmt: skip
            survived.append(False)
            steps.append(0)
            at_rest.append(False)
            pushed_at.append(None)
            landing.append(None)
            pushed_swing.append(None)
            if not task.full_grid:
                break
            continue
        ok = r.survived and (task.condition == "standing" or len(r.pushes) > 0)
        survived.append(ok)
        steps.append(r.steps_taken)
        at_rest.append(ok and r.came_to_rest)
        pushed_at.append(float(r.pushes[0][0]) if r.pushes else None)
        errors = landing_distances(r.landing_errors)
        landing.append(float(errors.max()) if errors.size else None)
        pushed_swing.append(
            _swinging_at(r, r.pushes[0][0]) if r.pushes and task.condition == "walking" else None
        )
        if all(survived):
            best = J
        elif not task.full_grid:
            break
    return SeriesResult(
        task,
        tuple(survived),
        tuple(steps),
        best,
        at_rest=tuple(at_rest),
        pushed_at=tuple(pushed_at),
        pushed_swing_foot=tuple(pushed_swing),
        max_landing_error=tuple(landing),
    )


def _swinging_at(r: RunResult, t: float) -> str | None:
    """The foot swinging at time `t` of run `r` (None in double support)."""
    i = min(int(np.searchsorted(r.time, t - 1e-9)), len(r.time) - 1)
    return {"left": "right", "right": "left"}.get(r.stance[i])


def summarize(results: Sequence[SeriesResult], mass: float | Mapping[str, float]) -> dict[str, Any]:
    """condition → reference → direction (deg, str) → {impulse_Ns, delta_v_mps, …}.

    ``mass`` [kg]: of the robot, or per model name (`CampaignTask.model`): Δv = J / m uses
    the mass of the model each series ran on.
    """
    out: dict[str, Any] = {}
    for r in sorted(
        results, key=lambda x: (x.task.condition, x.task.reference, x.task.direction_deg)
    ):
        t = r.task
        m = mass[t.model] if isinstance(mass, Mapping) else mass
        entry = {
            "impulse_Ns": r.largest_survived,
            "delta_v_mps": r.largest_survived / m,
            "tried": list(t.impulses[: len(r.survived)]),
            "survived": list(r.survived),
            "steps": list(r.steps),
            "at_rest": list(r.at_rest),
            "pushed_at_s": list(r.pushed_at),
            "pushed_swing_foot": list(r.pushed_swing_foot),
            "max_landing_error_m": list(r.max_landing_error),
            "error": r.error,
        }
        out.setdefault(t.condition, {}).setdefault(t.reference, {})[f"{t.direction_deg:g}"] = entry
    return out


def plot(summary: dict[str, Any], path: Path) -> None:
    """Polar plot of the largest survived Δv per direction, one panel per condition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conditions = list(summary)
    fig, axes = plt.subplots(
        1,
        max(1, len(conditions)),
        subplot_kw={"projection": "polar"},
        figsize=(5 * max(1, len(conditions)), 5),
    )
    axes_list = np.atleast_1d(axes)
    for ax, cond in zip(axes_list, conditions, strict=False):
        for ref, by_dir in summary[cond].items():
            dirs = sorted(by_dir, key=float)
            th = [math.radians(float(d)) for d in dirs] + [math.radians(float(dirs[0]))]
            dv = [by_dir[d]["delta_v_mps"] for d in dirs] + [by_dir[dirs[0]]["delta_v_mps"]]
            ax.plot(th, dv, marker="o", label=ref)
        ax.set_title(f"{cond}: largest survived Δv [m/s]")
        ax.legend(loc="lower left", fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@contextmanager
def make_executor(kind: str, workers: int, scheduler: str | None) -> Iterator[Executor]:
    """A concurrent.futures Executor: "process" (default), "thread" or "dask"."""
    if kind == "process":
        with ProcessPoolExecutor(max_workers=workers) as ex:
            yield ex
    elif kind == "thread":
        with ThreadPoolExecutor(max_workers=workers) as ex:
            yield ex
    elif kind == "dask":
        from distributed import Client, LocalCluster

        if scheduler:
            client = Client(scheduler)
            cluster = None
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
            client = Client(cluster)
        try:
            yield client.get_executor()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        raise ValueError(f'executor must be "process", "thread" or "dask"; got "{kind}"')


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point (``balance-campaign``): run the grid, write JSON + PNG."""
    from balance_estimators.suite import SWING_LEG_MODELS, WALKING_SWING_LEG, swing_leg_arg

    ap = argparse.ArgumentParser(prog="balance-campaign", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("campaign"), help="output directory")
    ap.add_argument(
        "--impulses",
        type=str,
        default="3,6,9,12,15,18,21,24",
        help="impulses J [N·s], comma separated",
    )
    ap.add_argument("--directions", type=int, default=8)
    ap.add_argument("--references", type=str, default=",".join(REFERENCES))
    ap.add_argument("--conditions", type=str, default=",".join(CONDITIONS))
    ap.add_argument("--duration", type=float, default=2.5, help="simulated time after the push [s]")
    ap.add_argument("--walk-speed", type=float, default=0.15, help="walking command [m/s]")
    ap.add_argument(
        "--walk-lateral-speed",
        type=float,
        default=0.0,
        help="walking: sideways command [m/s] (cmd_vel linear y, + = left; with --walk-speed 0 "
        "a sideways walk)",
    )
    ap.add_argument(
        "--walk-push-after",
        type=float,
        default=1.0,
        help="walking: push at the first Swing entry after this time [s] (1 s: the first "
        "step of the walk; later: steady walking)",
    )
    ap.add_argument(
        "--walk-swing-foot",
        choices=("any", "left", "right"),
        default="any",
        help="walking: push at the first Swing of this foot after --walk-push-after "
        "(any: whichever swings first)",
    )
    ap.add_argument(
        "--walk-push-delay",
        type=float,
        default=0.0,
        help="walking: the push starts this long after that Swing entry [s] (0: at the "
        "entry, the middle of the foot's flight; 0.06 at 0.1 m/s: in Drop)",
    )
    ap.add_argument("--executor", choices=("process", "thread", "dask"), default="process")
    ap.add_argument("--scheduler", type=str, default=None, help="Dask scheduler address")
    ap.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2) - 1))
    ap.add_argument(
        "--full-grid",
        action="store_true",
        help="try every impulse in every direction (not only up to the first fall) and "
        "report the survived / at-rest counts over the grid",
    )
    ap.add_argument(
        "--controller",
        choices=("ik", "qp"),
        default="qp",
        help="whole-body tracking: ik (IK + static feed-forward on the PD servos) or qp "
        "(momentum QP joint torques with contact forces)",
    )
    ap.add_argument(
        "--swing-leg",
        choices=SWING_LEG_MODELS,
        default="moving",
        help="single support, the balance points see the whole robot's momentum (moving, the "
        "thesis), the robot with its lifted leg held still (locked) or only the leg's sideways "
        "momentum removed (lateral; config/estimator.yaml momentum.swing_leg)",
    )
    ap.add_argument(
        "--walking-swing-leg",
        type=swing_leg_arg,
        default=WALKING_SWING_LEG,
        help="the swing-leg model of the points the gait uses while walking is commanded, "
        f"optionally per estimator ('<model>,<estimator>=<model>...'; default "
        f"{WALKING_SWING_LEG!r} as config/estimator.yaml momentum.walking_swing_leg; '' = the "
        "--swing-leg points throughout)",
    )
    ap.add_argument(
        "--gait",
        type=str,
        default="{}",
        help="GaitParameters overrides as a JSON object (flat names, e.g. '{\"max_step_length\": 0.3}')",
    )
    ap.add_argument(
        "--qp",
        type=str,
        default="{}",
        help="QpParameters overrides as a JSON object (e.g. '{\"com_kp\": 100}')",
    )
    args = ap.parse_args(argv)

    from tqdm import tqdm

    from balance_estimators.robot import load_robot
    from sim_bridge.pushes import MAX_PUSH_FORCE
    from sim_bridge.sim import resolve_model

    refs = [r for r in args.references.split(",") if r]
    conds = [c for c in args.conditions.split(",") if c]
    bad = [r for r in refs if r not in REFERENCES] + [c for c in conds if c not in CONDITIONS]
    if bad:
        ap.error(
            f"unknown references/conditions {bad}; known {list(REFERENCES)} / {list(CONDITIONS)}"
        )
    if args.directions < 1:
        ap.error(f"--directions must be ≥ 1 (directions 360°/n apart); got {args.directions}")
    if args.workers < 1:
        ap.error(f"--workers must be ≥ 1; got {args.workers}")
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        ap.error(f"--duration must be a finite time > 0 s; got {args.duration}")
    for option in ("walk_speed", "walk_lateral_speed"):
        if not math.isfinite(getattr(args, option)):
            flag = "--" + option.replace("_", "-")
            ap.error(f"{flag} must be a finite speed [m/s]; got {getattr(args, option)}")
    if not (math.isfinite(args.walk_push_after) and args.walk_push_after >= 0.0):
        ap.error(f"--walk-push-after must be a time ≥ 0 s; got {args.walk_push_after}")
    if not (math.isfinite(args.walk_push_delay) and args.walk_push_delay >= 0.0):
        ap.error(f"--walk-push-delay must be a time ≥ 0 s; got {args.walk_push_delay}")
    impulses = _parse_impulses(ap, args.impulses, MAX_PUSH_FORCE * PUSH_DURATION)
    gait = _json_object(ap, "--gait", args.gait)
    qp = _json_object(ap, "--qp", args.qp)
    _check_overrides(ap, gait, qp, refs)
    tasks = tasks_for(
        impulses,
        args.directions,
        refs,
        conds,
        args.duration,
        args.walk_speed,
        args.full_grid,
        args.controller,
        gait,
        qp,
        args.walk_push_after,
        args.walk_swing_foot,
        args.walk_lateral_speed,
        args.walk_push_delay,
        args.swing_leg,
        args.walking_swing_leg,
    )
    # Δv = J / m with the mass of the model the series run on.
    masses = {m: load_robot(resolve_model(m)).mass for m in sorted({t.model for t in tasks})}
    results: list[SeriesResult] = []
    with make_executor(args.executor, args.workers, args.scheduler) as ex:
        futures: list[Future[SeriesResult]] = [ex.submit(run_series, t) for t in tasks]
        pending = dict(zip(futures, tasks, strict=True))
        for fut in tqdm(
            as_completed(futures), total=len(futures), desc="push series", file=sys.stderr
        ):
            try:
                results.append(fut.result())
            except Exception as exc:  # one broken series must not lose the campaign
                task = pending[fut]
                results.append(SeriesResult(task, (), (), 0.0, f"{type(exc).__name__}: {exc}"))
    summary = summarize(results, masses)
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {
        "model": tasks[0].model if len(masses) == 1 else sorted(masses),
        "mass_kg": next(iter(masses.values())) if len(masses) == 1 else masses,
        "push_duration_s": PUSH_DURATION,
        "push_body": "torso",
        "impulses_Ns": impulses,
        "directions_deg": "0 = pushing +x (from behind), counter-clockwise",
        "tasks": [asdict(t) for t in tasks[:1]],
        "largest_survived": summary,
    }
    (args.out / "campaign.json").write_text(json.dumps(doc, indent=2), encoding="utf-8")
    status = 0
    try:
        plot(summary, args.out / "campaign.png")
    except Exception as exc:  # the JSON is written; say what is missing
        print(
            f"balance-campaign: could not write {args.out / 'campaign.png'}: "
            f"{type(exc).__name__}: {exc}",
            file=sys.stderr,
        )
        status = 1
    for cond, by_ref in summary.items():
        for ref, by_dir in by_ref.items():
            cells = " ".join(
                f"{d:>5}°:{v['impulse_Ns']:5.1f}{'!' if v['error'] else ''}"
                for d, v in by_dir.items()
            )
            print(f"{cond:9s} {ref:6s} J_max [N·s] {cells}")
            if args.full_grid:
                tried = sum(len(v["survived"]) for v in by_dir.values())
                ok = sum(sum(v["survived"]) for v in by_dir.values())
                rest = sum(sum(v["at_rest"]) for v in by_dir.values())
                print(f"{'':9s} {ref:6s} full grid: {ok}/{tried} survived, {rest} at rest")
            worst = [e for v in by_dir.values() for e in v["max_landing_error_m"] if e is not None]
            if worst:
                print(
                    f"{'':9s} {ref:6s} landing error: worst {100 * max(worst):.1f} cm, median of "
                    f"the runs' worst {100 * float(np.median(worst)):.1f} cm"
                )
    failed = [
        (cond, ref, d, v["error"])
        for cond, by_ref in summary.items()
        for ref, by_dir in by_ref.items()
        for d, v in by_dir.items()
        if v["error"]
    ]
    if failed:
        print(
            f"balance-campaign: {len(failed)} of {len(results)} push series failed (shown as "
            f"0 N·s, marked !; errors in {args.out / 'campaign.json'}):",
            file=sys.stderr,
        )
        for cond, ref, d, error in failed:
            print(f"  {cond} {ref} {d}°: {error}", file=sys.stderr)
        status = 1
    return status


def _parse_impulses(ap: argparse.ArgumentParser, text: str, limit: float) -> list[float]:
    """The impulses of ``--impulses`` [N·s]; ap.error unless all are finite, in (0, limit]."""
    items = [x.strip() for x in text.split(",") if x.strip()]
    bad: list[str] = []
    impulses: list[float] = []
    for x in items:
        try:
            j = float(x)
        except ValueError:
            j = math.nan
        if math.isfinite(j) and 0.0 < j <= limit:
            impulses.append(j)
        else:
            bad.append(x)
    if bad or not impulses:
        got = ", ".join(repr(b) for b in bad) if bad else f"no impulse in {text!r}"
        ap.error(
            f"--impulses must be impulses J in (0, {limit:g}] N·s, comma separated (a "
            f"{PUSH_DURATION:g} s push of at most {limit / PUSH_DURATION:g} N); got {got}"
        )
    return impulses


def _json_object(ap: argparse.ArgumentParser, option: str, text: str) -> dict[str, Any]:
    """``text`` parsed as a JSON object; ap.error otherwise."""
    try:
        value = json.loads(text)
    except ValueError as exc:
        ap.error(f"{option} must be a JSON object of parameter overrides; got {text!r} ({exc})")
    if not isinstance(value, dict):
        ap.error(f"{option} must be a JSON object of parameter overrides; got {text!r}")
    return value


def _check_overrides(
    ap: argparse.ArgumentParser, gait: dict[str, Any], qp: dict[str, Any], refs: Sequence[str]
) -> None:
    """ap.error unless the ``--gait`` / ``--qp`` overrides build the parameters every series
    will build (`runner.run`: the gait with each series' reference and stepping switch)."""
    from balance_estimators.control.momentum_qp import QpParameters
    from balance_estimators.errors import BalanceError
    from balance_estimators.gait.state_machine import GaitParameters

    for ref in refs:
        reference, stepping = _series_reference(ref)
        values = {"walk_reference": reference, **gait}
        values.setdefault("reference", reference)
        values.setdefault("stepping_enabled", stepping)
        try:
            GaitParameters.from_mapping(values)
        except (BalanceError, TypeError, ValueError) as exc:
            ap.error(f"--gait: {type(exc).__name__}: {exc}")
    try:
        QpParameters.from_mapping(dict(qp))
    except (BalanceError, TypeError, ValueError) as exc:
        ap.error(f"--qp: {type(exc).__name__}: {exc}")


def _series_reference(reference: str) -> tuple[str, bool]:
    """The gait reference and stepping switch of a campaign reference ("lean": SFPE, off)."""
    stepping = reference != "lean"
    return (reference if stepping else "sfpe"), stepping


if __name__ == "__main__":
    raise SystemExit(main())

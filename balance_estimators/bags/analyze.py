"""Offline push analysis of recorded bags: ``balance-analyze BAG...`` (no ROS needed).

For each bag: read the recorded robot states (``/joint_states`` + ``/base_odom`` +
``/foot_contacts``), recompute every balance point with the library's estimator suite, with the parameters of
the packaged ``config/estimator.yaml`` (what ``estimator_node`` runs; ``--estimator-config``
another file, or ``defaults`` for ``EstimatorConfig()``)
(batched, :meth:`~balance_estimators.suite.BalanceEstimator.estimate_batch`; never the
recorded ``/balance/estimate``), find the pushes (``/sim/push`` ground truth, else the
momentum balance of :mod:`~balance_estimators.bags.events`), the foot lift-offs and
touchdowns, and a fall (pelvis below a fraction of its initial height). Per push and
estimator it reports:

* a foot lift-off is a loss of its ``/foot_contacts`` contact after which the sole
  rises at least ``--liftoff-clearance`` (1 cm) above where it stood, its lowest point
  computed from the recorded states (an unloaded foot that tips up or hovers while the
  robot leans loses contact without a step);
* when the estimator flagged ``step_needed``: the first raising at or after the push start,
  or, if the flag was already up before the push (in walking every single support raises
  it), when that flag was raised — a negative time, not a response to the push;
* its lead time before the first foot lift-off after the push, and before the fall;
* its predicted step location at that lift-off vs the actual landing point (mean COP of the
  stepping foot over the first 0.1 s of the new contact), error in m;
* whether balance was recovered (no fall before the next push / the end of the bag).

Results go to a terminal table, ``analysis.csv``, ``analysis.json`` and PNG plots
(balance points' x and y over time with the foot extents, like thesis Figs. 4.7/4.8, and a
top-down view with support polygons, predicted and actual footholds).

Damaged input never hides the readable part: problems are listed in the report and the
JSON; the command exits non-zero only when no bag was readable at all.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import multiprocessing as mp
import os
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml
from numpy.typing import NDArray
from tqdm import tqdm

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.events import (
    LIFTOFF_CLEARANCE,
    FootEvent,
    PushEvent,
    detect_fall,
    foot_events,
    pushes_from_momentum,
    pushes_from_samples,
)
from balance_estimators.bags.recording import Recording, load_recording
from balance_estimators.errors import BalanceError, ConfigError, StateError
from balance_estimators.robot import Robot, load_robot
from balance_estimators.suite import (
    ESTIMATORS,
    BalanceEstimator,
    BatchEstimate,
    EstimatorConfig,
    config_from_params,
)
from balance_estimators.support_polygon import sole_points_from_mjcf

__all__ = [
    "LIBRARY_DEFAULTS",
    "AnalysisOptions",
    "BagAnalysis",
    "EstimatorOutcome",
    "PushOutcome",
    "analyze_bag",
    "analyze_recording",
    "estimate_recording",
    "main",
    "sole_heights",
    "states_from_recording",
    "write_outputs",
]

FloatArray = NDArray[np.float64]
MODELS_DIR = Path(__file__).resolve().parents[2] / "sim_bridge" / "models"
LANDING_WINDOW = 0.1
"""Seconds of new contact over which the landing point (mean foot COP) is taken."""


@dataclass(frozen=True)
class AnalysisOptions:
    """Knobs of the analysis.

    Attributes:
        model: robot description (MJCF/URDF path or bundled model name); None → the bag's
            ``custom_data.robot_model``, else ``biped``.
        estimator_config: ``config/estimator.yaml``-style file for the suite; None → the
            packaged ``config/estimator.yaml`` (what ``estimator_node`` runs), the string
            :data:`DEFAULTS_KEYWORD` → the library defaults ``EstimatorConfig()``.
        fall_height_fraction: a fall is the base below this fraction of its first height.
        liftoff_clearance: a contact loss of a foot is a lift-off only if the foot's lowest
            sole point (from the recorded joint states and odometry) then rises at least this
            much, m (:data:`~balance_estimators.bags.events.LIFTOFF_CLEARANCE`, measured on
            the sample bags); ≤ 0: the ``/foot_contacts`` flags alone.
        workers: processes for the estimator batch (None → 2 above 100 000 states, else 1).
        progress: tqdm progress bars.
        plots: write PNG plots.
    """

    model: str | None = None
    estimator_config: Path | str | None = None
    fall_height_fraction: float = 0.6
    liftoff_clearance: float = LIFTOFF_CLEARANCE
    workers: int | None = None
    progress: bool = False
    plots: bool = True


@dataclass(frozen=True)
class EstimatorOutcome:
    """How one estimator did on one push (times in s; None when the event did not happen).

    Attributes:
        name: estimator (icp, dcm, fpe, fpe3d, gfpe, sfpe).
        first_flag: raising of the ``step_needed`` flag up at the push start, s after the push
            start: negative when it was already up at the last state before the push (raised
            before it, e.g. by a walking step's single support), else the first raising at or
            after the push start.
        lead_to_liftoff: lift-off time − flag time, s (> 0: flagged before the foot lifted).
        lead_to_fall: fall time − flag time, s.
        predicted_step: the estimator's point (x, y) at the lift-off, m.
        step_error: |predicted − actual landing point|, m.
    """

    name: str
    first_flag: float | None
    lead_to_liftoff: float | None
    lead_to_fall: float | None
    predicted_step: tuple[float, float] | None
    step_error: float | None


@dataclass(frozen=True)
class PushOutcome:
    """One push and what followed it.

    Attributes:
        push: the push event (direction, impulse).
        window_end_ns: end of the push's analysis window (next push or end of bag), ns.
        liftoff, touchdown: first foot lift-off after the push and that foot's next touchdown.
        landing_point: actual landing point (x, y), m.
        fall_ns: stamp of the fall in the window, ns.
        recovered: no fall in the window.
        outcome: ``"fell"``, ``"stepped"`` or ``"leaned"`` (no foot lifted).
        estimators: per-estimator outcomes, in ESTIMATORS order.
    """

    push: PushEvent
    window_end_ns: int
    liftoff: FootEvent | None
    touchdown: FootEvent | None
    landing_point: tuple[float, float] | None
    fall_ns: int | None
    recovered: bool
    outcome: str
    estimators: tuple[EstimatorOutcome, ...]


LIBRARY_DEFAULTS = "library defaults (EstimatorConfig(); estimator_node runs config/estimator.yaml)"
"""``BagAnalysis.estimator_config`` with ``--estimator-config defaults``."""
DEFAULTS_KEYWORD = "defaults"
"""``--estimator-config`` value (and ``AnalysisOptions.estimator_config``) for the library
defaults instead of a parameter file."""


def resolve_estimator_config(choice: Path | str | None) -> tuple[str | None, str | None]:
    """(the parameter file the analysis recomputes the points with, or None for the library
    defaults; a note when the default file could not be found). `choice` itself; for None
    the packaged ``config/estimator.yaml`` (the file ``estimator_node`` loads, so the offline
    points are the ones the node published live), or the library defaults with a note where
    the package ships no parameter file; None (library defaults) for
    :data:`DEFAULTS_KEYWORD`."""
    if choice is None:
        from balance_estimators.nodes.common import config_path

        try:
            return str(config_path("estimator.yaml")), None
        except ConfigError as err:
            return None, f"{err}: the points are the library defaults' (--estimator-config FILE)"
    if str(choice) == DEFAULTS_KEYWORD:
        return None, None
    return str(choice), None


@dataclass(frozen=True)
class BagAnalysis:
    """Everything found in one bag (``pushes`` empty when there were none)."""

    path: Path
    states: int
    duration: float
    t0_ns: int
    """Time origin of the reported times, ns (see :func:`time_origin`)."""
    robot: str
    push_source: str
    pushes: tuple[PushOutcome, ...]
    fall_ns: int | None
    problems: tuple[str, ...] = ()
    estimator_config: str = LIBRARY_DEFAULTS
    """The parameter file the points were recomputed with, or :data:`LIBRARY_DEFAULTS`."""
    recording: Recording | None = field(default=None, repr=False, compare=False)
    estimates: BatchEstimate | None = field(default=None, repr=False, compare=False)
    estimator: BalanceEstimator | None = field(default=None, repr=False, compare=False)


# -- robot and states ----------------------------------------------------------------------
def _robot_path(model: str) -> Path:
    path = Path(model)
    if path.suffix in (".xml", ".urdf") and path.exists():
        return path
    bundled = MODELS_DIR / f"{model}.xml"
    if bundled.exists():
        return bundled
    known = sorted(p.stem for p in MODELS_DIR.glob("*.xml"))
    msg = f"robot model {model!r} is neither a description file nor a bundled model {known}"
    raise BagError(msg)


@lru_cache(maxsize=4)
def _make_estimator(model_path: str, config_path: str | None) -> BalanceEstimator:
    """The suite for a robot description and optional parameter file (cached: analysing
    several bags of one robot loads it once; the suite is used by one caller at a time)."""
    if config_path:
        try:
            doc = yaml.safe_load(Path(config_path).read_text(encoding="utf-8"))
            params = doc["estimator_node"]["ros__parameters"]
        except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
            msg = f"{config_path}: not an estimator_node parameter file ({err})"
            raise BagError(msg) from None
        robot = load_robot(model_path, root_body=str(params.get("root_body", "pelvis")))
        # the bag's robot, not the file's robot_model: its feet.*.sole corners apply only to
        # the model they were measured on (feet.sole_model), else the soles are the model's
        return BalanceEstimator(robot, config_from_params({**params, "robot_model": model_path}))
    return BalanceEstimator(load_robot(model_path), EstimatorConfig())


def states_from_recording(robot: Robot, rec: Recording) -> tuple[FloatArray, FloatArray]:
    """Pinocchio ``(Q, V)`` (N, nq), (N, nv) of every recorded state, in one pass.

    The batched form of :func:`balance_estimators.robot.state_from_joint_state`: free flyer
    from ``/base_odom`` (pose; twist in the root frame, as nav_msgs/Odometry and Pinocchio
    both use), joints by name from ``/joint_states``.

    Raises:
        StateError: a model joint is missing from the joint states (names are listed).
    """
    n = len(rec)
    Q = np.tile(np.asarray(robot.neutral().q, dtype=float), (n, 1))
    V = np.zeros((n, robot.model.nv))
    if robot.floating:
        quat = rec.base_orientation
        norm = np.linalg.norm(quat, axis=1, keepdims=True)
        norm[norm == 0.0] = 1.0
        Q[:, 0:3] = rec.base_position
        Q[:, 3:7] = quat / norm
        V[:, 0:3] = rec.base_linear_velocity
        V[:, 3:6] = rec.base_angular_velocity
    column = {name: i for i, name in enumerate(rec.joint_names)}
    for joint in robot.joints:
        if joint.name not in column:
            msg = (
                f"/joint_states lacks model joint {joint.name!r}; recorded: {list(rec.joint_names)}"
            )
            raise StateError(msg)
        i = column[joint.name]
        if joint.unbounded:
            Q[:, joint.idx_q] = np.cos(rec.joint_positions[:, i])
            Q[:, joint.idx_q + 1] = np.sin(rec.joint_positions[:, i])
        else:
            Q[:, joint.idx_q] = rec.joint_positions[:, i]
        V[:, joint.idx_v] = rec.joint_velocities[:, i]
    return Q, V


def _feet_columns(est: BalanceEstimator, rec: Recording) -> tuple[list[int], list[str]]:
    """Recording foot columns for the suite's (left, right) feet, and notes if guessed."""
    notes: list[str] = []
    cols: list[int] = []
    for k, foot in enumerate((est.config.left_foot, est.config.right_foot)):
        if foot.body in rec.foot_names:
            cols.append(rec.foot_names.index(foot.body))
        elif len(rec.foot_names) > k:
            cols.append(k)
            notes.append(
                f"{rec.path}: foot {foot.body!r} not in /foot_contacts {list(rec.foot_names)}; "
                f"using column {k} ({rec.foot_names[k]!r})"
            )
        else:
            msg = f"{rec.path}: /foot_contacts has {len(rec.foot_names)} feet; need 2"
            raise BagError(msg)
    return cols, notes


def _combined_cop(rec: Recording, cols: Sequence[int]) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Normal-force weighted COP of the feet in contact (N, 3), and where it exists."""
    fz = np.clip(rec.contact_force[:, cols, 2], 0.0, None) * rec.in_contact[:, cols]
    total = fz.sum(axis=1)
    ok = total > 0.0
    cop = np.zeros((len(rec), 3))
    cop[ok] = (fz[ok, :, None] * rec.cop[ok][:, cols]).sum(axis=1) / total[ok, None]
    return cop, ok


def sole_heights(est: BalanceEstimator, rec: Recording, Q: FloatArray | None = None) -> FloatArray:
    """Height of each foot's lowest sole corner per state, m (N, nf) in the recording's foot
    columns (forward kinematics of the recorded states, ``Q`` from
    :func:`states_from_recording` if given); NaN for a foot column the suite has no foot
    for. Computed only where the lift-off test reads it (:func:`foot_events`): the states
    out of contact and the last one in contact before each; NaN elsewhere (most states of
    a bag are in contact: the full pass cost as much as the estimators)."""
    robot = est.robot
    if Q is None:
        Q, _ = states_from_recording(robot, rec)
    cols, _ = _feet_columns(est, rec)
    feet = []
    for col, foot in zip(cols, (est.config.left_foot, est.config.right_foot), strict=True):
        sole = (
            foot.sole if foot.sole is not None else sole_points_from_mjcf(robot.source, foot.body)
        )
        feet.append(
            (col, robot.model.getFrameId(foot.body), np.asarray(sole, float).reshape(-1, 3))
        )
    out = np.full((len(rec), len(rec.foot_names)), np.nan)
    off = ~np.asarray(rec.in_contact, dtype=bool)
    needed = off.copy()
    needed[:-1] |= off[1:]  # the last state in contact before a lost contact
    data = robot.create_data()
    for i in np.flatnonzero(np.any(needed[:, [c for c, _, _ in feet]], axis=1)):
        pin.forwardKinematics(robot.model, data, Q[i])
        for col, fid, sole in feet:
            if needed[i, col]:
                M = pin.updateFramePlacement(robot.model, data, fid)
                out[i, col] = float(np.min(sole @ M.rotation[2] + M.translation[2]))
    return out


_WORKER: BalanceEstimator | None = None


def _init_worker(model_path: str, config_path: str | None) -> None:
    global _WORKER
    _WORKER = _make_estimator(model_path, config_path)


def _run_chunk(args: tuple[FloatArray, FloatArray, NDArray[np.bool_], FloatArray | None]) -> Any:
    assert _WORKER is not None
    Q, V, C, P = args
    return _WORKER.estimate_batch(Q, V, C, P)


def _concat(parts: Sequence[BatchEstimate]) -> BatchEstimate:
    names = BatchEstimate.__dataclass_fields__.keys()
    return BatchEstimate(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in names})


def estimate_recording(
    est: BalanceEstimator,
    rec: Recording,
    *,
    workers: int | None = None,
    progress: bool = False,
    model_path: str | None = None,
    config_path: str | None = None,
    chunk: int = 2000,
) -> tuple[BatchEstimate, list[str]]:
    """Every balance point of every recorded state (the suite's batched path).

    States with a foot in contact use the measured COP (normal-force weighted over the
    feet), the others none. With ``workers`` > 1 (needs ``model_path``) the states are split
    over worker processes, each with its own estimator.
    """
    Q, V = states_from_recording(est.robot, rec)
    cols, notes = _feet_columns(est, rec)
    C = rec.in_contact[:, cols]
    cop, has_cop = _combined_cop(rec, cols)
    n = len(rec)
    tasks: list[tuple[FloatArray, FloatArray, NDArray[np.bool_], FloatArray | None]] = []
    slices: list[NDArray[np.intp]] = []
    for start in range(0, n, chunk):
        idx = np.arange(start, min(n, start + chunk))
        for mask, use_cop in ((has_cop[idx], True), (~has_cop[idx], False)):
            sel = idx[mask]
            if sel.size:
                tasks.append((Q[sel], V[sel], C[sel], cop[sel] if use_cop else None))
                slices.append(sel)
    nworkers = (
        workers if workers is not None else (min(2, os.cpu_count() or 1) if n > 100_000 else 1)
    )
    bar = tqdm(total=n, unit="state", desc="estimating", disable=not progress, leave=False)
    results: list[BatchEstimate] = []
    with bar:
        if nworkers > 1 and model_path is not None and len(tasks) > 1:
            global _WORKER
            if "fork" in mp.get_all_start_methods():
                # forked workers inherit this estimator: no model loading per worker
                _WORKER = est
                pool = ProcessPoolExecutor(nworkers, mp_context=mp.get_context("fork"))
            else:
                pool = ProcessPoolExecutor(
                    nworkers, initializer=_init_worker, initargs=(model_path, config_path)
                )
            with pool:
                for sel, res in zip(slices, pool.map(_run_chunk, tasks), strict=True):
                    results.append(res)
                    bar.update(sel.size)
        else:
            for (q, v, c, p), sel in zip(tasks, slices, strict=True):
                results.append(est.estimate_batch(q, v, c, p))
                bar.update(sel.size)
    if not results:
        empty = est.estimate_batch(
            np.zeros((0, est.robot.model.nq)), np.zeros((0, est.robot.model.nv))
        )
        return empty, notes
    merged = _concat(results)
    order = np.argsort(np.concatenate(slices), kind="stable")
    names = BatchEstimate.__dataclass_fields__.keys()
    return BatchEstimate(**{k: getattr(merged, k)[order] for k in names}), notes


# -- events → outcomes -----------------------------------------------------------------------
def _index_at(stamps: NDArray[np.int64], stamp_ns: int) -> int:
    """Index of the first state at or after ``stamp_ns`` (clamped to the last state)."""
    return min(int(np.searchsorted(stamps, stamp_ns, side="left")), stamps.size - 1)


def _landing_point(rec: Recording, foot: int, start: int) -> tuple[float, float] | None:
    stamps = rec.stamps_ns
    end = int(np.searchsorted(stamps, stamps[start] + LANDING_WINDOW * 1e9, side="right"))
    window = np.arange(start, max(end, start + 1))
    window = window[rec.in_contact[window, foot]]
    if window.size == 0:
        return None
    xy = rec.cop[window, foot, :2].mean(axis=0)
    return (float(xy[0]), float(xy[1]))


def analyze_recording(
    rec: Recording,
    batch: BatchEstimate,
    pushes: Sequence[PushEvent],
    *,
    fall_height_fraction: float = 0.6,
    sole_height: FloatArray | None = None,
    liftoff_clearance: float = LIFTOFF_CLEARANCE,
) -> tuple[tuple[PushOutcome, ...], int | None]:
    """Per-push outcomes from the states, the recomputed estimates and the pushes.

    ``sole_height`` (:func:`sole_heights`) and ``liftoff_clearance``: which contact losses
    are lift-offs (:func:`~balance_estimators.bags.events.foot_events`); without the
    heights, the contact flags alone."""
    stamps = rec.stamps_ns
    fall_idx = detect_fall(rec, height_fraction=fall_height_fraction)
    fall_ns = int(stamps[fall_idx]) if fall_idx is not None else None
    events = foot_events(rec, sole_height=sole_height, min_clearance=liftoff_clearance)
    out: list[PushOutcome] = []
    end_of_bag = int(stamps[-1]) if stamps.size else 0
    for k, push in enumerate(pushes):
        window_end = pushes[k + 1].start_ns if k + 1 < len(pushes) else end_of_bag + 1
        liftoff = next(
            (
                e
                for e in events
                if e.kind == "liftoff"
                and push.start_ns <= e.stamp_ns < window_end
                and (fall_ns is None or e.stamp_ns < fall_ns)
            ),
            None,
        )
        touchdown = None
        landing = None
        if liftoff is not None:
            touchdown = next(
                (
                    e
                    for e in events
                    if e.kind == "touchdown"
                    and e.foot == liftoff.foot
                    and e.stamp_ns > liftoff.stamp_ns
                ),
                None,
            )
            if touchdown is not None:
                landing = _landing_point(rec, rec.foot_names.index(touchdown.foot), touchdown.index)
        fell = fall_ns is not None and push.start_ns <= fall_ns < window_end
        start_idx = _index_at(stamps, push.start_ns)
        stop_idx = int(np.searchsorted(stamps, window_end, side="left"))
        outcomes: list[EstimatorOutcome] = []
        for e, name in enumerate(ESTIMATORS):
            flagged = batch.step_needed[:stop_idx, e] & batch.valid[:stop_idx, e]
            if start_idx > 0 and flagged[start_idx - 1] and stamps[start_idx - 1] < push.start_ns:
                raised = start_idx - 1  # up before the push: report when it was raised
                while raised > 0 and flagged[raised - 1]:
                    raised -= 1
                flag_ns: int | None = int(stamps[raised])
            else:
                hit = np.flatnonzero(flagged[start_idx:])
                flag_ns = int(stamps[start_idx + hit[0]]) if hit.size else None
            lead_lift = (
                (liftoff.stamp_ns - flag_ns) * 1e-9
                if liftoff is not None and flag_ns is not None
                else None
            )
            lead_fall = (
                (fall_ns - flag_ns) * 1e-9
                if fell and fall_ns is not None and flag_ns is not None
                else None
            )
            predicted = None
            error = None
            if liftoff is not None:
                p = batch.points[liftoff.index, e]
                if batch.valid[liftoff.index, e]:
                    predicted = (float(p[0]), float(p[1]))
                    if landing is not None:
                        error = math.hypot(predicted[0] - landing[0], predicted[1] - landing[1])
            outcomes.append(
                EstimatorOutcome(
                    name,
                    (flag_ns - push.start_ns) * 1e-9 if flag_ns is not None else None,
                    lead_lift,
                    lead_fall,
                    predicted,
                    error,
                )
            )
        outcome = "fell" if fell else ("stepped" if liftoff is not None else "leaned")
        out.append(
            PushOutcome(
                push,
                window_end,
                liftoff,
                touchdown,
                landing,
                fall_ns if fell else None,
                not fell,
                outcome,
                tuple(outcomes),
            )
        )
    return tuple(out), fall_ns


def analyze_bag(path: str | Path, options: AnalysisOptions | None = None) -> BagAnalysis:
    """Analyse one bag (see the module docstring).

    Raises:
        BagError: nothing readable, a required topic missing, or an unknown robot model.
    """
    opts = options or AnalysisOptions()
    rec = load_recording(path, progress=opts.progress)
    model = opts.model or rec.custom_data.get("robot_model") or "biped"
    model_path = _robot_path(model)
    config, note = resolve_estimator_config(opts.estimator_config)
    est = _make_estimator(str(model_path), config)
    problems = list(rec.problems) + ([note] if note else [])
    if len(rec) == 0:
        msg = f"bag {str(rec.path)!r}: no complete robot state (joint states + odometry + contacts)"
        raise BagError(msg)
    if not rec.base_position[0, 2] > 0.0:
        problems.append(
            f"{rec.path}: the base starts at z = {rec.base_position[0, 2]:.3f} m; /base_odom is "
            "expected in a world frame with the ground at z = 0 (as the sim bridge publishes "
            "it), so the balance points and the fall detection are not meaningful here"
        )
    batch, notes = estimate_recording(
        est,
        rec,
        workers=opts.workers,
        progress=opts.progress,
        model_path=str(model_path),
        config_path=config,
    )
    problems += notes
    if rec.pushes is not None:
        pushes = pushes_from_samples(rec.pushes)
        source = "sim"
    else:
        pushes = pushes_from_momentum(rec, est.robot.mass, batch.com_velocity)
        source = "momentum"
        fall_idx = detect_fall(rec, height_fraction=opts.fall_height_fraction)
        if fall_idx is not None:  # after a fall the body's ground contact looks like pushes
            pushes = [p for p in pushes if p.start_ns < rec.stamps_ns[fall_idx]]
    heights = sole_heights(est, rec) if opts.liftoff_clearance > 0.0 else None
    outcomes, fall_ns = analyze_recording(
        rec,
        batch,
        pushes,
        fall_height_fraction=opts.fall_height_fraction,
        sole_height=heights,
        liftoff_clearance=opts.liftoff_clearance,
    )
    analysis = BagAnalysis(
        path=rec.path,
        states=len(rec),
        duration=float(rec.t[-1]) if len(rec) else 0.0,
        t0_ns=time_origin(rec),
        robot=str(model_path),
        push_source=source,
        pushes=outcomes,
        fall_ns=fall_ns,
        problems=tuple(problems),
        estimator_config=config or LIBRARY_DEFAULTS,
        recording=rec,
        estimates=batch,
        estimator=est,
    )
    return analysis


# -- outputs ---------------------------------------------------------------------------------
def _fmt(x: float | None, *, signed: bool = True, digits: int = 3) -> str:
    """A table cell: "—" for a missing value, else the number (signed for time offsets)."""
    if x is None:
        return "—"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


SIM_TIME_LIMIT_NS = 86_400 * 10**9
"""Stamps below one day are taken as simulation time and reported as they are."""


def time_origin(rec: Recording) -> int:
    """Origin of reported times: 0 for simulation time (stamps < 1 day), else the first
    state's stamp (wall-clock bags report seconds since their first state)."""
    return 0 if rec.t0_ns < SIM_TIME_LIMIT_NS else rec.t0_ns


def _seconds(stamp_ns: int | None, t0_ns: int) -> float | None:
    return None if stamp_ns is None else (stamp_ns - t0_ns) * 1e-9


def format_table(analysis: BagAnalysis) -> str:
    """The terminal report of one bag."""
    lines = [
        f"{analysis.path}: {analysis.states} states over {analysis.duration:.2f} s, "
        f"{len(analysis.pushes)} push(es) [{analysis.push_source}]"
        + (
            f", FALL at {_seconds(analysis.fall_ns, analysis.t0_ns):.3f} s"
            if analysis.fall_ns is not None
            else ""
        ),
        f"  points recomputed with {analysis.estimator_config}",
    ]
    for i, p in enumerate(analysis.pushes):
        ev = p.push
        lift = _seconds(p.liftoff.stamp_ns, analysis.t0_ns) if p.liftoff else None
        lines.append(
            f"  push {i + 1} at {_seconds(ev.start_ns, analysis.t0_ns):.3f} s for "
            f"{ev.duration * 1e3:.0f} ms: |J| = {ev.horizontal_impulse:.2f} N·s towards "
            f"{ev.direction_deg:+.0f}° → {p.outcome}"
            + (f", lift-off {p.liftoff.foot} at {lift:.3f} s" if p.liftoff and lift else "")
            + (
                f", landing ({p.landing_point[0]:.3f}, {p.landing_point[1]:.3f}) m"
                if p.landing_point
                else ""
            )
            + ("" if p.recovered else ", NOT recovered")
        )
        lines.append(
            f"    {'estimator':<9} {'flag (s)':>9} {'lead→lift-off':>14} {'lead→fall':>10} "
            f"{'step error (m)':>15}"
        )
        for e in p.estimators:
            lines.append(
                f"    {e.name:<9} {_fmt(e.first_flag):>9} {_fmt(e.lead_to_liftoff):>14} "
                f"{_fmt(e.lead_to_fall):>10} {_fmt(e.step_error, signed=False):>15}"
            )
    for problem in analysis.problems:
        lines.append(f"  skipped: {problem}")
    return "\n".join(lines)


CSV_FIELDS = (
    "bag",
    "push",
    "push_source",
    "push_start_s",
    "push_duration_s",
    "impulse_x",
    "impulse_y",
    "impulse_z",
    "impulse_horizontal",
    "direction_deg",
    "outcome",
    "recovered",
    "liftoff_foot",
    "liftoff_s",
    "touchdown_s",
    "fall_s",
    "landing_x",
    "landing_y",
    "estimator",
    "first_flag_s",
    "lead_to_liftoff_s",
    "lead_to_fall_s",
    "predicted_x",
    "predicted_y",
    "step_error_m",
)


def _rows(analysis: BagAnalysis) -> list[dict[str, Any]]:
    rows = []
    t0 = analysis.t0_ns
    for i, p in enumerate(analysis.pushes):
        base = {
            "bag": str(analysis.path),
            "push": i + 1,
            "push_source": analysis.push_source,
            "push_start_s": _seconds(p.push.start_ns, t0),
            "push_duration_s": p.push.duration,
            "impulse_x": float(p.push.impulse[0]),
            "impulse_y": float(p.push.impulse[1]),
            "impulse_z": float(p.push.impulse[2]),
            "impulse_horizontal": p.push.horizontal_impulse,
            "direction_deg": p.push.direction_deg,
            "outcome": p.outcome,
            "recovered": p.recovered,
            "liftoff_foot": p.liftoff.foot if p.liftoff else None,
            "liftoff_s": _seconds(p.liftoff.stamp_ns, t0) if p.liftoff else None,
            "touchdown_s": _seconds(p.touchdown.stamp_ns, t0) if p.touchdown else None,
            "fall_s": _seconds(p.fall_ns, t0),
            "landing_x": p.landing_point[0] if p.landing_point else None,
            "landing_y": p.landing_point[1] if p.landing_point else None,
        }
        for e in p.estimators:
            rows.append(
                {
                    **base,
                    "estimator": e.name,
                    "first_flag_s": e.first_flag,
                    "lead_to_liftoff_s": e.lead_to_liftoff,
                    "lead_to_fall_s": e.lead_to_fall,
                    "predicted_x": e.predicted_step[0] if e.predicted_step else None,
                    "predicted_y": e.predicted_step[1] if e.predicted_step else None,
                    "step_error_m": e.step_error,
                }
            )
    return rows


def to_json(analysis: BagAnalysis) -> dict[str, Any]:
    """JSON-ready summary of one bag (times in s from the first state)."""
    t0 = analysis.t0_ns
    return {
        "bag": str(analysis.path),
        "robot": analysis.robot,
        "estimator_config": analysis.estimator_config,
        "states": analysis.states,
        "duration_s": analysis.duration,
        "time_origin_ns": analysis.t0_ns,
        "push_source": analysis.push_source,
        "fall_s": _seconds(analysis.fall_ns, t0),
        "pushes": [
            {
                "start_s": _seconds(p.push.start_ns, t0),
                "duration_s": p.push.duration,
                "impulse": [float(x) for x in p.push.impulse],
                "impulse_horizontal": p.push.horizontal_impulse,
                "direction_deg": p.push.direction_deg,
                "peak_force": [float(x) for x in p.push.peak_force],
                "outcome": p.outcome,
                "recovered": p.recovered,
                "liftoff": (
                    {"foot": p.liftoff.foot, "t_s": _seconds(p.liftoff.stamp_ns, t0)}
                    if p.liftoff
                    else None
                ),
                "touchdown_s": _seconds(p.touchdown.stamp_ns, t0) if p.touchdown else None,
                "landing_point": list(p.landing_point) if p.landing_point else None,
                "fall_s": _seconds(p.fall_ns, t0),
                "estimators": {
                    e.name: {
                        "first_flag_s": e.first_flag,
                        "lead_to_liftoff_s": e.lead_to_liftoff,
                        "lead_to_fall_s": e.lead_to_fall,
                        "predicted_step": list(e.predicted_step) if e.predicted_step else None,
                        "step_error_m": e.step_error,
                    }
                    for e in p.estimators
                },
            }
            for p in analysis.pushes
        ],
        "problems": list(analysis.problems),
    }


def write_outputs(
    analyses: Sequence[BagAnalysis],
    failures: Sequence[tuple[str, str]],
    out_dir: Path,
    *,
    plots: bool = True,
) -> list[Path]:
    """Write ``analysis.csv``, ``analysis.json`` and (optionally) PNGs into ``out_dir``: per
    bag ``<name>_points.png`` and ``<name>_topdown.png``, ``<name>_2_…`` for the second bag
    of the same name (bags in different directories)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    csv_path = out_dir / "analysis.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for analysis in analyses:
            writer.writerows(_rows(analysis))
    written.append(csv_path)
    json_path = out_dir / "analysis.json"
    doc = {
        "bags": [to_json(a) for a in analyses],
        "unreadable": [{"bag": bag, "error": error} for bag, error in failures],
    }
    json_path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    written.append(json_path)
    if plots:
        from balance_estimators.bags.plots import plot_analysis

        used: set[str] = set()
        for analysis in analyses:
            if analysis.recording is not None and analysis.estimates is not None:
                name = analysis.path.name.removesuffix(".mcap")
                stem, k = name, 1
                while stem in used:
                    k += 1
                    stem = f"{name}_{k}"
                used.add(stem)
                written += plot_analysis(analysis, out_dir, stem)
    return written


# -- command line ----------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="balance-analyze",
        description=(
            "Analyse recorded pushes in MCAP bags: recompute every balance point from the "
            "recorded states, report step-needed lead times, step errors and falls."
        ),
    )
    parser.add_argument("bags", nargs="+", type=Path, help="bag directories or .mcap files")
    parser.add_argument(
        "-o", "--output", type=Path, default=Path("analysis"), help="output directory"
    )
    parser.add_argument("--model", help="robot description path or bundled model name")
    parser.add_argument(
        "--estimator-config",
        metavar="FILE|defaults",
        help=(
            "estimator_node parameter file the points are recomputed with (default: the "
            "packaged config/estimator.yaml, what estimator_node runs); 'defaults' for the "
            "library's EstimatorConfig()"
        ),
    )
    parser.add_argument(
        "--fall-height-fraction",
        type=float,
        default=0.6,
        help="a fall is the pelvis below this fraction of its first height (default 0.6)",
    )
    parser.add_argument(
        "--liftoff-clearance",
        type=float,
        default=LIFTOFF_CLEARANCE,
        metavar="M",
        help=(
            "a lost foot contact is a lift-off only if the sole then rises this high, m "
            f"(default {LIFTOFF_CLEARANCE}); 0: the /foot_contacts flags alone"
        ),
    )
    parser.add_argument("--workers", type=int, help="estimator processes (default: auto)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``balance-analyze BAG...``.

    Returns:
        0 if at least one bag was readable (problems are reported), 1 if none was, 2 on
        bad arguments.
    """
    args = _parser().parse_args(argv)
    opts = AnalysisOptions(
        model=args.model,
        estimator_config=args.estimator_config,
        fall_height_fraction=args.fall_height_fraction,
        liftoff_clearance=args.liftoff_clearance,
        workers=args.workers,
        progress=not args.no_progress and sys.stderr.isatty(),
        plots=not args.no_plots,
    )
    analyses: list[BagAnalysis] = []
    failures: list[tuple[str, str]] = []
    for bag in args.bags:
        try:
            analysis = analyze_bag(bag, opts)
        except BalanceError as err:
            failures.append((str(bag), str(err)))
            print(f"error: {err}", file=sys.stderr)
            continue
        except Exception as err:  # a bag this tool did not foresee: say so, go on with the rest
            text = f"{bag}: cannot be analysed ({type(err).__name__}: {err})"
            failures.append((str(bag), text))
            print(f"error: {text}", file=sys.stderr)
            continue
        analyses.append(analysis)
        _say(format_table(analysis))
    try:
        written = write_outputs(analyses, failures, args.output, plots=opts.plots)
    except OSError as err:
        print(f"error: cannot write results to {args.output}: {err}", file=sys.stderr)
        return 1
    _say(f"wrote {', '.join(str(p) for p in written)}")
    return 0 if analyses else 1


def _say(text: str) -> None:
    """Print to stdout; a closed pipe (``balance-analyze … | head``) is not an error."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # keep the results being written


if __name__ == "__main__":
    sys.exit(main())

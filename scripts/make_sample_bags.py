#!/usr/bin/env python3
"""Regenerate the sample recordings in ``bags/`` with the project's own simulation.

Every bag is a rosbag2 MCAP directory written in-process (no DDS) by
:class:`balance_estimators.bags.simrecord.SimBagRecorder`: state topics at 500 Hz, the
estimator suite's ``/balance/estimate`` at 100 Hz, ``/balance/markers`` at 25 Hz, pushes on
``/sim/push``. Two controllers: ``hold`` (the servos hold the standing keyframe; the
simulator alone) and ``gait`` (the closed loop of ``balance_estimators.gait.runner``: suite
→ state machine → IK, stepping with the SFPE as reference; its targets go to
``/gait/targets``). ``bags/README.md`` describes each scenario.

Each bag's ``custom_data.code_version`` is the commit it was recorded at
(:func:`code_version`). The ``gait_walk_*`` bags (walking 0.1 m/s, pushes at the first Swing
after 2 s) were recorded at ``fbb1030``, whose biped gait and servos are those of
``1dab062`` (servo damping); the other bags are older (no ``code_version``).

Usage::

    .venv/bin/python scripts/make_sample_bags.py            # all scenarios into bags/
    .venv/bin/python scripts/make_sample_bags.py --only stand_push_forward_fall --force
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from balance_estimators.bags.simrecord import RecordingSimulation, SimBagRecorder
from balance_estimators.robot import load_robot
from balance_estimators.suite import BalanceEstimator
from sim_bridge.sim import Simulation

ROOT = Path(__file__).resolve().parents[1]
STATE_EVERY = 2
"""Physics steps (1 ms) per recorded state: 500 Hz."""
ESTIMATE_EVERY = 5
"""Recorded states per estimate: 100 Hz."""
MARKERS_EVERY = 4
"""Estimates per marker array: 25 Hz."""


@dataclass(frozen=True)
class Push:
    """A push: start time (s), body, world force (N), duration (s); ``during="swing"``
    (gait only): at the first Swing entry after ``time``."""

    time: float
    force: tuple[float, float, float]
    duration: float = 0.1
    body: str = "torso"
    during: str = "time"


@dataclass(frozen=True)
class Scenario:
    """One sample recording.

    Attributes:
        name: bag directory name.
        description: one sentence for bags/README.md and the bag's custom_data.
        duration: simulated seconds.
        pushes: the pushes applied.
        controller: ``"hold"`` — the servos hold the standing keyframe (no stepping);
            ``"gait"`` — the gait runner's closed loop (stepping enabled).
        cmd_vel: walking command for ``gait``: (t_start, vx, vy) entries.
    """

    name: str
    description: str
    duration: float
    pushes: tuple[Push, ...] = field(default_factory=tuple)
    controller: str = "hold"
    keyframe: str = "standing"
    cmd_vel: tuple[tuple[float, float, float], ...] = ()


WALK = ((0.5, 0.1, 0.0),)
"""Walking command of the ``gait_walk_*`` scenarios: 0.1 m/s forward from 0.5 s (as
``scripts/walk_sweep.py``); without a push it walks 10 s at 0.095, 0.1 and 0.105 m/s."""


def walking(
    name: str, what: str, force: tuple[float, float, float] | None = None, duration: float = 6.0
) -> Scenario:
    """A ``gait_walk_*`` scenario: WALK, and ``force`` [N] for 0.1 s at the first Swing after
    2 s (none if None); ``what`` finishes the description."""
    head = "Walking 0.1 m/s (command from 0.5 s)"
    pushes = () if force is None else (Push(2.0, force, during="swing"),)
    return Scenario(name, f"{head}{what}", duration, pushes, controller="gait", cmd_vel=WALK)


SCENARIOS: tuple[Scenario, ...] = (
    Scenario(
        "stand_push_forward_small",
        "Standing biped, 5 N·s forward push on the torso, absorbed without a step "
        "(servos hold the standing pose; the robot sways and settles).",
        3.0,
        (Push(0.5, (50.0, 0.0, 0.0)),),
    ),
    Scenario(
        "stand_push_lateral_small",
        "Standing biped, 6 N·s push to the left (+y) on the torso, absorbed without a step.",
        3.0,
        (Push(0.5, (0.0, 60.0, 0.0)),),
    ),
    Scenario(
        "stand_push_forward_fall",
        "Standing biped, 12 N·s forward push on the torso with no stepping controller: "
        "the robot tips over its toes and falls (pelvis ends near the ground).",
        3.0,
        (Push(0.5, (120.0, 0.0, 0.0)),),
    ),
    Scenario(
        "stand_push_sequence",
        "Standing biped, three small pushes from different directions (forward-left, "
        "backward, right), each absorbed without a step.",
        4.5,
        (
            Push(0.5, (35.0, 35.0, 0.0)),
            Push(1.8, (-40.0, 0.0, 0.0)),
            Push(3.1, (0.0, -70.0, 0.0)),
        ),
    ),
    Scenario(
        "gait_push_left_9Ns",
        "Standing biped under the balance controller (SFPE stepping reference), 9 N·s push to "
        "the left (+y) on the torso: absorbed by leaning, no step.",
        2.5,
        (Push(0.5, (0.0, 90.0, 0.0)),),
        controller="gait",
    ),
    Scenario(
        "gait_push_forward_11Ns",
        "Standing biped under the balance controller, 11 N·s forward push: one step forward, "
        "then standing again.",
        3.0,
        (Push(0.5, (110.0, 0.0, 0.0)),),
        controller="gait",
    ),
    Scenario(
        "gait_push_forward_left_11Ns",
        "Standing biped under the balance controller, 11 N·s push towards 45° (forward-left): "
        "one step, then standing again.",
        3.0,
        (Push(0.5, (77.78, 77.78, 0.0)),),
        controller="gait",
    ),
    Scenario(
        "gait_push_forward_right_11Ns",
        "Standing biped under the balance controller, 11 N·s push towards −45° "
        "(forward-right): one step, then standing again.",
        3.0,
        (Push(0.5, (77.78, -77.78, 0.0)),),
        controller="gait",
    ),
    walking(
        "gait_walk_no_push",
        ", no push: the reference for the gait_walk_push "
        "bags (the same walk, unpushed, walks to the end).",
    ),
    walking(
        "gait_walk_push_forward_4Ns",
        "; 4 N·s forward push (+x, from behind) at the first Swing after 2 s: walks on to the end.",
        (40.0, 0.0, 0.0),
    ),
    walking(
        "gait_walk_push_backward_3Ns",
        "; 3 N·s backward push (−x, from the front) at "
        "the first Swing after 2 s: the next step goes back, then walks on to the end.",
        (-30.0, 0.0, 0.0),
    ),
    walking(
        "gait_walk_push_left_4Ns",
        "; 4 N·s push to the left (+y) at the first Swing after 2 s: walks on to the end.",
        (0.0, 40.0, 0.0),
    ),
    walking(
        "gait_walk_push_right_6Ns",
        "; 6 N·s push to the right (−y) at the first Swing after 2 s: walks on to the end.",
        (0.0, -60.0, 0.0),
    ),
    walking(
        "gait_walk_push_left_10Ns_fall",
        "; 10 N·s push to the left (+y) at the first "
        "Swing after 2 s: steps, then falls (the same walk without a push stays up).",
        (0.0, 100.0, 0.0),
        duration=4.0,
    ),
    Scenario(
        "gait_push_forward_20Ns_fall",
        "Standing biped under the balance controller, 20 N·s forward push: the controller "
        "steps but cannot catch the fall.",
        2.5,
        (Push(0.5, (200.0, 0.0, 0.0)),),
        controller="gait",
    ),
)


def code_version() -> str:
    """``git log -1 --format=%h`` of the checkout, ``+dirty`` when the simulated code
    (balance_estimators, sim_bridge, config) has uncommitted changes, ``unknown`` without
    git."""
    try:
        head = subprocess.run(
            ["git", "log", "-1", "--format=%h"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "balance_estimators", "sim_bridge", "config"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def record(scenario: Scenario, out_dir: Path, *, force: bool = False) -> Path:
    """Simulate one scenario and record it into ``out_dir/<name>``."""
    path = out_dir / scenario.name
    if path.exists():
        if not force:
            msg = f"{path} exists; use --force to regenerate it"
            raise SystemExit(msg)
        if not (path / "metadata.yaml").exists():
            msg = f"{path} exists but is not a bag; not deleting it"
            raise SystemExit(msg)
        shutil.rmtree(path)
    if scenario.controller not in ("hold", "gait"):
        msg = f"controller {scenario.controller!r} is not one of hold, gait"
        raise SystemExit(msg)
    sim = Simulation("biped", keyframe=scenario.keyframe)
    estimator = BalanceEstimator(load_robot(sim.path))
    custom = {
        "scenario": scenario.name,
        "description": scenario.description,
        "controller": scenario.controller,
        "generator": "scripts/make_sample_bags.py",
        "code_version": code_version(),
    }
    with SimBagRecorder(
        path,
        sim,
        estimator,
        estimate_every=ESTIMATE_EVERY,
        markers_every=MARKERS_EVERY,
        custom_data=custom,
        ordered=scenario.controller == "gait",
    ) as recorder:
        if scenario.controller == "hold":
            for push in scenario.pushes:
                sim.apply_push(
                    push.body, np.asarray(push.force), duration=push.duration, start_time=push.time
                )
            sim.run(scenario.duration, callback=recorder, every=STATE_EVERY)
        else:
            from balance_estimators.gait import runner

            result = runner.run(
                runner.scenario(
                    duration=scenario.duration,
                    keyframe=scenario.keyframe,
                    pushes=[
                        runner.Push(p.time, p.force, p.duration, p.body, during=p.during)
                        for p in scenario.pushes
                    ],
                    cmd_vel=scenario.cmd_vel,
                    reference="sfpe",
                    stepping=True,
                    stop_on_fall=False,
                ),
                RecordingSimulation(sim, recorder, STATE_EVERY),
            )
            recorder.record_run_targets(result)
            recorder.recorder.set_custom_data("gait_survived", str(result.survived).lower())
            recorder.recorder.set_custom_data("gait_steps_taken", str(result.steps_taken))
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate the selected (default: all) sample bags."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "bags", help="output directory")
    parser.add_argument("--only", nargs="*", help="scenario names (default: all)")
    parser.add_argument("--force", action="store_true", help="replace existing bags")
    parser.add_argument("--list", action="store_true", help="list the scenarios and exit")
    args = parser.parse_args(argv)
    if args.list:
        for s in SCENARIOS:
            print(f"{s.name}: {s.description}")
        return 0
    if args.only and (unknown := set(args.only) - {s.name for s in SCENARIOS}):
        parser.error(f"unknown scenarios {sorted(unknown)}; known: {[s.name for s in SCENARIOS]}")
    chosen = [s for s in SCENARIOS if not args.only or s.name in args.only]
    # Every target is checked before anything is recorded (record() checks again).
    blocked = [
        f"{path} exists; use --force to regenerate it"
        if not args.force
        else f"{path} exists but is not a bag; not deleting it"
        for path in (args.out / s.name for s in chosen)
        if path.exists() and (not args.force or not (path / "metadata.yaml").exists())
    ]
    if blocked:
        parser.error("; ".join(blocked))
    args.out.mkdir(parents=True, exist_ok=True)
    failed: list[str] = []
    for scenario in chosen:
        try:
            path = record(scenario, args.out, force=args.force)
        except Exception as exc:  # reported; the other scenarios go on
            failed.append(scenario.name)
            partial = args.out / scenario.name
            if partial.exists():  # absent or removed (--force) before: this run's half bag
                shutil.rmtree(partial)
            print(f"{scenario.name}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
            continue
        size = sum(f.stat().st_size for f in path.iterdir())
        print(f"{path}: {size / 1e6:.2f} MB")
    if failed:
        print(
            f"{len(failed)} of {len(chosen)} scenarios failed ({', '.join(failed)}); "
            f"the other {len(chosen) - len(failed)} were recorded",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

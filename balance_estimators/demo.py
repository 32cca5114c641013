"""`make demo`: the bundled biped pushed from several directions, recorded and plotted.

Default mode: one headless lockstep simulation (``sim_bridge.Simulation`` + estimator suite +
gait state machine + whole-body IK, :func:`balance_estimators.gait.runner.run`) of the 30 kg
biped standing: pushes (0.1 s on the torso, thesis section 3.3) from several directions, small
ones absorbed by leaning, the last two (15 N·s from behind, then from the right) by a step with
the SFPE as reference, after which the robot steps back to its stance at rest; then walking
on a cmd_vel (0.25 m/s, the ICP as walking reference) and stopping, and walking sideways to
the left (0.1 m/s) and stopping. Written to
``bags/demo_<UTC timestamp>/``: the MCAP bag (state topics, /balance/estimate, /sim/push,
/gait/targets) and ``demo.png`` (balance points, COM and footsteps). Prints a summary table:
push, direction, impulse, response (leaned / steps taken, steps back), survived.
``--quick`` runs two pushes and two short walks (for tests).

``--states [FILE]``: the former demo — the estimator suite on bundled robot states (the
standing biped given the velocities in ``balance_estimators/data/demo_states.yaml``).

Exit status: 0; 2 for a bad ``--out`` or ``--states`` file (one line on stderr, nothing run);
1 when the run failed (a BalanceError or OSError: the table, bag and plot keep what ran
before it, and the error is one line on stderr).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import BalanceError, ConfigError, describe_error

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult

__all__ = ["DemoPush", "load_states", "main", "outcomes", "pushes_for"]

ROOT = Path(__file__).resolve().parent.parent
STATES = Path(__file__).resolve().parent / "data" / "demo_states.yaml"
PUSH_DURATION = 0.1  # s (thesis section 3.3)
PUSH_INTERVAL = 2.5  # s after a leaning push: time to come to rest
STEP_INTERVAL = 4.0  # s after a stepping push: time to recover, rest and step back to the stance
STOP_TIME = 3.0  # s simulated after the walking command returns to zero
STEPPING_IMPULSE = 12.0  # N·s, pushes of the demo this large are caught by a step
WALK_SPEED = 0.25  # m/s, reached after the gait's acceleration ramp (max_walk_acceleration)
SIDE_SPEED = 0.1  # m/s, then walking to the left (cmd_vel linear y)
STATE_EVERY = 2  # physics steps (1 ms) between recorded states: 500 Hz
ESTIMATE_EVERY = 10  # recorded states between /balance/estimate messages: 50 Hz


@dataclass(frozen=True)
class DemoPush:
    """A scheduled push: start time [s], direction [deg] (0 = +x, pushed from behind;
    90 = +y, to the left) and impulse F·T [N·s]."""

    time: float
    direction_deg: float
    impulse: float

    @property
    def rest_time(self) -> float:
        """When the robot is back at rest after this push [s]: the next push or the walk."""
        return self.time + (STEP_INTERVAL if self.impulse >= STEPPING_IMPULSE else PUSH_INTERVAL)

    @property
    def force(self) -> tuple[float, float, float]:
        """World-frame force [N] over :data:`PUSH_DURATION`."""
        f = self.impulse / PUSH_DURATION
        a = math.radians(self.direction_deg)
        return (f * math.cos(a), f * math.sin(a), 0.0)


def pushes_for(quick: bool, start: float = 0.5) -> list[DemoPush]:
    """The pushes of the demo from `start` [s]: leaning-sized (5–6 N·s), then stepping ones,
    15 N·s (Δv = 0.5 m/s, the issue's target) from behind, then from the right (pushing to
    +y), each caught by one step after which the robot steps back to its stance (measured
    2026-12-18). Single runs near the thresholds are chaotic: while tuning the step back, the
    same second push was leaned out in one version and caught by a step in the next, and
    15 N·s from the front fell in one (the pairs of pushes in the README: 23 of 24 survived).

    With the momentum QP leaning alone absorbs up to 10 N·s from behind (12 N·s is the
    runner test's one-step push from a square stance).
    """
    plan = [(90.0, 5.0), (0.0, 12.0)] if quick else [
        (90.0, 6.0), (0.0, 5.0), (180.0, 5.0), (270.0, 6.0), (0.0, 15.0), (90.0, 15.0),
    ]  # fmt: skip
    out, t = [], start
    for d, j in plan:
        out.append(DemoPush(t, d, j))
        t = out[-1].rest_time
    return out


@dataclass(frozen=True)
class PushOutcome:
    """What one push did: recovery steps and steps back to the stance completed before the
    next push, and whether the robot stood."""

    push: DemoPush
    steps: int
    survived: bool | None  # None: already fallen before this push
    realigns: int = 0

    @property
    def response(self) -> str:
        """ "leaned", "1 step", "2 steps, 1 back", …"""
        if self.steps == 0 and self.realigns == 0:
            return "leaned"
        text = f"{self.steps} step{'s' * (self.steps != 1)}"
        return text + (f", {self.realigns} back" if self.realigns else "")


def outcomes(result: RunResult, pushes: Sequence[DemoPush], end: float) -> list[PushOutcome]:
    """Per push: footsteps between its start and the next push (or `end` [s]); survived =
    no fall (or error, ``RunResult.error_at``) in that window (None when the run had ended
    before it)."""
    stop = result.fell_at if result.fell_at is not None else result.error_at
    out: list[PushOutcome] = []
    for i, p in enumerate(pushes):
        t1 = pushes[i + 1].time if i + 1 < len(pushes) else end
        steps = sum(1 for ts, _, _ in result.footsteps if p.time <= ts < t1)
        back = sum(1 for ts, _, _ in result.realign_footsteps if p.time <= ts < t1)
        if stop is not None and stop < p.time:
            out.append(PushOutcome(p, steps, None, back))
        else:
            stood = stop is None or stop >= t1
            out.append(PushOutcome(p, steps, stood, back))
    return out


def run_demo(out_root: Path, quick: bool) -> int:
    """Simulate, record, plot and print the summary; return 0, or 1 when something failed.

    An error during the run (BalanceError or OSError) ends it where it happened: the bag is
    closed with what was recorded, the plot and the table show what ran (later rows "not
    run"), and the error is printed on one line to stderr.
    """
    from balance_estimators.bags.simrecord import RecordingSimulation, SimBagRecorder
    from balance_estimators.gait.runner import Push, run, scenario
    from balance_estimators.robot import load_robot
    from balance_estimators.suite import BalanceEstimator
    from sim_bridge.sim import Simulation

    # The walk starts from the stance the last step back left (square).
    pushes = pushes_for(quick, start=0.5)
    walk_start = pushes[-1].rest_time
    walk_time = 1.5 if quick else 6.0
    side_start = walk_start + walk_time + STOP_TIME
    side_time = 1.5 if quick else 4.0
    duration = side_start + side_time + STOP_TIME
    stamp = datetime.now(UTC).strftime("%Y%m%d_%H%M%S")
    bag = out_root / f"demo_{stamp}"
    try:
        sim = Simulation("biped", keyframe="standing", viewer=False)
        estimator = BalanceEstimator(load_robot(sim.path))
    except (BalanceError, OSError) as exc:
        _fail(f"cannot set up the simulation: {describe_error(exc)}")
        return 1
    print(
        f"balance_estimation demo: biped {estimator.robot.mass:.1f} kg, lockstep "
        f"{sim.timestep * 1e3:.0f} ms physics, {len(pushes)} pushes of {PUSH_DURATION} s on the "
        f"torso, then walking at {WALK_SPEED} m/s for {walk_time} s and sideways at {SIDE_SPEED} "
        f"m/s for {side_time} s; {duration:.1f} s simulated"
    )
    custom = {"demo": "pushes then walking", "reference": "sfpe", "walk_reference": "icp"}
    result: RunResult | None = None
    error: str | None = None  # what stopped the run
    error_at: float | None = None
    mcap: Path | str = bag
    bag_error: str | None = None
    try:
        with SimBagRecorder(
            bag, sim, estimator, estimate_every=ESTIMATE_EVERY, custom_data=custom, ordered=True
        ) as rec:
            mcap = rec.recorder.mcap_path
            try:
                result = run(
                    scenario(
                        duration=duration,
                        pushes=[Push(p.time, p.force, PUSH_DURATION) for p in pushes],
                        cmd_vel=(
                            (walk_start, WALK_SPEED, 0.0),
                            (walk_start + walk_time, 0.0, 0.0),
                            (side_start, 0.0, SIDE_SPEED),
                            (side_start + side_time, 0.0, 0.0),
                        ),
                        reference="sfpe",
                        stop_on_fall=True,  # the recording ends at a fall; later pushes are n/a
                        stop_on_error=True,  # an error ends the run with what it computed
                    ),
                    RecordingSimulation(sim, rec, STATE_EVERY),
                )
            except (BalanceError, OSError) as exc:  # raised outside a step: no result
                error = describe_error(exc)
            if result is not None and result.error is not None:
                error, error_at = result.error, result.error_at
            if result is not None:
                rec.record_run_targets(result)
            if error is None and result is not None:
                rec.recorder.set_custom_data("gait_survived", str(result.survived).lower())
                rec.recorder.set_custom_data("gait_steps_taken", str(result.steps_taken))
            else:
                rec.recorder.set_custom_data("demo_error", error or "")
                if error_at is not None:
                    rec.recorder.set_custom_data("demo_error_time", f"{error_at:.3f}")
    except (BalanceError, OSError) as exc:  # the bag could not be created or finished
        bag_error = describe_error(exc)
    if result is None:
        print(f"bag:  {f'not written ({bag_error})' if bag_error else mcap}")
        _fail(f"the run failed before it produced a result: {error or bag_error}")
        return 1
    png: Path | str
    try:
        png = _plot(result, bag / "demo.png")
    except (BalanceError, OSError, ValueError) as exc:
        png = f"not written ({describe_error(exc)})"
    _print_summary(result, pushes, estimator.robot.mass, walk_start, walk_time, side_start,
                   side_time, error, error_at)  # fmt: skip
    print(f"bag:  {f'not written ({bag_error})' if bag_error else mcap}\nplot: {png}")
    failures = []
    if error is not None:
        where = "" if error_at is None else f" at t = {error_at:.2f} s"
        failures.append(f"the run stopped{where}: {error}")
    if bag_error is not None:
        failures.append(f"the bag was not finished: {bag_error}")
    if isinstance(png, str):
        failures.append(f"the plot was not written: {png.removeprefix('not written ')}")
    if failures:
        _fail("; ".join(failures) + " (the table shows what ran)")
        return 1
    return 0


def _plot(result: RunResult, path: Path) -> Path:
    from balance_estimators.gait.plotting import plot_run

    return plot_run(
        result, path, "biped: pushes (SFPE stepping), then walking ahead and sideways (ICP)"
    )


def _fail(message: str) -> None:
    """Print `message` as one line on stderr."""
    print(f"balance-demo: {message}", file=sys.stderr)


def _print_summary(
    result: RunResult,
    pushes: Sequence[DemoPush],
    mass: float,
    walk_start: float,
    walk_time: float,
    side_start: float,
    side_time: float,
    error: str | None,
    error_at: float | None,
) -> None:
    """The table of the pushes, the walks and the outcome. With an `error` at `error_at`
    [s] (``RunResult.error_at``: the run ended there), what came after it is "not run"."""
    rows = outcomes(result, pushes, walk_start)
    print(f"\n{'push':>4}  {'t [s]':>5}  {'direction':>9}  {'impulse':>10}  {'Δv [m/s]':>8}  "
          f"{'response':<14}  survived")  # fmt: skip
    for i, o in enumerate(rows, start=1):
        response = o.response
        ok = "n/a (fallen)" if o.survived is None else ("yes" if o.survived else "NO")
        if error_at is not None and o.survived is not True:
            ok = f"error at t = {error_at:.2f} s" if o.survived is False else "not run"
            response = response if o.survived is False else "-"
        print(
            f"{i:>4}  {o.push.time:5.1f}  {o.push.direction_deg:7.0f} °  "
            f"{o.push.impulse:6.1f} N·s  {o.push.impulse / mass:8.2f}  "
            f"{response:<14}  {ok}"
        )
    for what, t0, t1, axis in (
        (f"walking at {WALK_SPEED} m/s", walk_start, walk_start + walk_time, 0),
        (f"walking sideways (left) at {SIDE_SPEED} m/s", side_start, side_start + side_time, 1),
    ):
        if error_at is not None and error_at < t0:
            summary = f"not run (the run stopped at t = {error_at:.2f} s)"
        elif error_at is not None and error_at < t1:
            steps = sum(1 for ts, _, _ in result.footsteps if t0 <= ts < t1)
            summary = (
                f"stopped by an error at t = {error_at:.2f} s after {steps} "
                f"step{'s' * (steps != 1)}"
            )
        else:
            summary = walk_summary(result, t0, t1, axis)
        print(f"\n{what} for {t1 - t0} s: {summary}", end="")
    print()
    if error_at is not None:
        outcome = f"stopped by an error at t = {error_at:.2f} s"
    else:
        outcome = "survived" if result.survived else "fell"
    print(f"outcome: {outcome}, {result.steps_taken} steps, "
          f"wall time {result.wall_time:.1f} s")  # fmt: skip
    print(landing_summary(result.landing_errors))


def walk_summary(result: RunResult, t0: float, t1: float, axis: int) -> str:
    """Steps taken from t0 to t1 [s], the COM's travel along world `axis` (0 = x, 1 = y), and
    whether the robot stayed up (or when it fell)."""
    steps = sum(1 for ts, _, _ in result.footsteps if t0 <= ts < t1)
    plural = "s" * (steps != 1)
    fell = result.fell_at
    if fell is not None and fell < t0:
        return "n/a (fallen before it)"
    if fell is None or fell >= t1:
        i0 = int(np.searchsorted(result.time, t0))
        i1 = min(int(np.searchsorted(result.time, t1)), len(result.time) - 1)
        dist = float(result.com[i1, axis] - result.com[i0, axis])
        return f"{steps} step{plural}, {dist:+.2f} m along {'xy'[axis]}, stayed up"
    return (
        f"FELL after {steps} step{plural} at t = {fell:.2f} s (walking is fragile: single runs "
        "flip with the speed; see the README's walking sweep)"
    )


def landing_summary(errors: NDArray[np.float64]) -> str:
    """How far from where they were sent the feet landed (median and worst over the steps)."""
    from balance_estimators.gait.state_machine import landing_distances

    e = landing_distances(errors)
    if not e.size:
        return "footsteps: none landed"
    return (
        f"footsteps landed {100 * np.median(e):.1f} cm (median; worst {100 * e.max():.1f} cm) "
        f"from where the gait sent them, over {e.size} steps"
    )


def load_states(states: Path) -> dict[str, Any]:
    """The states file of ``--states``, checked: a YAML mapping with ``model`` (a model under
    ``sim_bridge/models/``), ``keyframe`` and a non-empty list ``states`` of ``{name, linear:
    [vx, vy, vz], angular: [wx, wy, wz]}``. Raises ConfigError saying what was expected, or
    OSError when the file cannot be read."""
    import yaml

    text = states.read_text()
    expected = (
        "expected a YAML mapping with model, keyframe and states: [{name, linear: [vx, vy, vz], "
        f"angular: [wx, wy, wz]}}, ...] like {STATES.name}"
    )
    try:
        spec = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"not YAML ({' '.join(str(exc).split())}); {expected}") from None
    if not isinstance(spec, dict) or not all(k in spec for k in ("model", "keyframe", "states")):
        raise ConfigError(expected)
    if not isinstance(spec["model"], str) or not isinstance(spec["keyframe"], str):
        raise ConfigError(f"model and keyframe must be names; {expected}")
    model = ROOT / "sim_bridge" / "models" / f"{spec['model']}.xml"
    if not model.is_file():
        raise ConfigError(f"model {spec['model']!r}: no such model ({model} does not exist)")
    items = spec["states"]
    if not isinstance(items, list) or not items:
        raise ConfigError(f"states must be a non-empty list; {expected}")
    for i, state in enumerate(items, start=1):
        ok = isinstance(state, dict) and "name" in state
        if isinstance(state, dict):
            for key in ("linear", "angular"):
                ok = ok and _is_vector3(state.get(key))
        if not ok:
            raise ConfigError(
                f"state {i}: expected {{name, linear: [vx, vy, vz], angular: [wx, wy, wz]}} "
                f"(finite numbers); got {state!r}"
            )
    return spec


def _is_vector3(value: Any) -> bool:
    """A list of three finite numbers."""
    return (
        isinstance(value, list)
        and len(value) == 3
        and all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            for x in value
        )
    )


def print_states(states: Path) -> int:
    """Print the balance points of every bundled state; return 0.

    Raises:
        ConfigError, OSError: the states file is missing or malformed (see `load_states`).
    """
    import mujoco
    import numpy as np

    from balance_estimators.robot import mujoco_to_pinocchio
    from balance_estimators.suite import ESTIMATORS, estimator_from_yaml

    spec = load_states(states)
    model_path = ROOT / "sim_bridge" / "models" / f"{spec['model']}.xml"
    estimator = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    model = mujoco.MjModel.from_xml_path(str(model_path))
    data = mujoco.MjData(model)
    try:
        key = model.key(spec["keyframe"]).id
    except KeyError:
        raise ConfigError(
            f"keyframe {spec['keyframe']!r}: the model {spec['model']!r} has no such keyframe"
        ) from None
    print(
        f"balance_estimation demo: {spec['model']} on keyframe '{spec['keyframe']}', "
        f"mass {estimator.robot.mass:.2f} kg\n"
    )
    for state in spec["states"]:
        mujoco.mj_resetDataKeyframe(model, data, key)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, data.qpos[3:7])
        data.qvel[0:3] = state["linear"]  # world frame
        data.qvel[3:6] = rot.reshape(3, 3).T @ np.asarray(state["angular"], dtype=float)  # body
        rs = mujoco_to_pinocchio(estimator.robot, data.qpos, data.qvel)
        r = estimator.estimate(rs.q, rs.v, contacts=(True, True))
        v = r.com_velocity
        print(
            f"== {state['name']}: COM ({r.com[0]:+.3f}, {r.com[1]:+.3f}, {r.com[2]:.3f}) m, "
            f"v_C ({v[0]:+.2f}, {v[1]:+.2f}, {v[2]:+.2f}) m/s"
        )
        print(f"   {'point':7s} {'x [m]':>8s} {'y [m]':>8s}  {'step?':5s}  status")
        for name in ESTIMATORS:
            p = getattr(r, name)
            print(
                f"   {name:7s} {p.point[0]:+8.3f} {p.point[1]:+8.3f}  "
                f"{'STEP' if p.step_needed else '-':5s}  "
                f"{p.status.name}{'' if p.valid else ' (invalid)'}"
            )
        print(
            f"   SFPE: E0 = {r.sfpe_energy:.2f} J, m g l0 = {r.sfpe_threshold:.2f} J, "
            f"alpha = {r.sfpe_alpha:.3f} rad; compute {r.compute_time * 1e6:.0f} us\n"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the simulation demo (default) or ``--states``; returns 0, 2 for a
    bad argument or input file (one line on stderr), 1 when the run failed (see `run_demo`)."""
    parser = argparse.ArgumentParser(prog="balance-demo", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--states", type=Path, nargs="?", const=STATES, default=None,
        help="print the estimator suite on bundled states (YAML file; default bundled)",
    )  # fmt: skip
    parser.add_argument("--quick", action="store_true", help="two pushes and two short walks")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "bags", help="directory for demo_<timestamp>/"
    )
    args = parser.parse_args(argv)
    try:
        import mujoco  # noqa: F401
        import pinocchio  # noqa: F401
    except ImportError as exc:
        print(
            f"balance-demo: not set up ({exc}); run `make demo` from the repository.",
            file=sys.stderr,
        )
        return 2
    if args.states is not None:
        try:
            load_states(args.states)
        except (ConfigError, OSError) as exc:
            _fail(f"--states {args.states}: {_reason(exc)}")
            return 2
        try:
            return print_states(args.states)
        except ConfigError as exc:  # e.g. a keyframe the model does not have
            _fail(f"--states {args.states}: {_reason(exc)}")
            return 2
        except (BalanceError, OSError) as exc:
            _fail(f"--states {args.states}: {describe_error(exc)}")
            return 1
    problem = _unwritable(args.out)
    if problem:
        _fail(f"--out {args.out}: expected a directory to write demo_<timestamp>/ in; {problem}")
        return 2
    return run_demo(args.out, args.quick)


def _reason(exc: BaseException) -> str:
    """Why a file argument was refused: the OS's reason, or the ConfigError's message."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror.lower()
    return " ".join(str(exc).split())


def _unwritable(out: Path) -> str | None:
    """Why `out` cannot hold the demo's bag directory (None: it can; it is created when
    missing, as the run would)."""
    existing = out
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a directory"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"cannot create it ({_reason(exc)})"
    if not os.access(out, os.W_OK | os.X_OK):
        return f"{out} is not writable"
    return None


if __name__ == "__main__":
    sys.exit(main())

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
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult

__all__ = ["DemoPush", "main", "outcomes", "pushes_for"]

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
    no fall in that window (None when the robot had fallen before it)."""
    out: list[PushOutcome] = []
    for i, p in enumerate(pushes):
        t1 = pushes[i + 1].time if i + 1 < len(pushes) else end
        steps = sum(1 for ts, _, _ in result.footsteps if p.time <= ts < t1)
        back = sum(1 for ts, _, _ in result.realign_footsteps if p.time <= ts < t1)
        if result.fell_at is not None and result.fell_at < p.time:
            out.append(PushOutcome(p, steps, None, back))
        else:
            stood = result.fell_at is None or result.fell_at >= t1
            out.append(PushOutcome(p, steps, stood, back))
    return out


def run_demo(out_root: Path, quick: bool) -> int:
    """Simulate, record, plot and print the summary; return 0."""
    from balance_estimators.bags.simrecord import RecordingSimulation, SimBagRecorder
    from balance_estimators.gait.plotting import plot_run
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
    sim = Simulation("biped", keyframe="standing", viewer=False)
    estimator = BalanceEstimator(load_robot(sim.path))
    print(
        f"balance_estimation demo: biped {estimator.robot.mass:.1f} kg, lockstep "
        f"{sim.timestep * 1e3:.0f} ms physics, {len(pushes)} pushes of {PUSH_DURATION} s on the "
        f"torso, then walking at {WALK_SPEED} m/s for {walk_time} s and sideways at {SIDE_SPEED} "
        f"m/s for {side_time} s; {duration:.1f} s simulated"
    )
    custom = {"demo": "pushes then walking", "reference": "sfpe", "walk_reference": "icp"}
    with SimBagRecorder(
        bag, sim, estimator, estimate_every=ESTIMATE_EVERY, custom_data=custom, ordered=True
    ) as rec:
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
            ),
            RecordingSimulation(sim, rec, STATE_EVERY),
        )
        rec.record_run_targets(result)
        rec.recorder.set_custom_data("gait_survived", str(result.survived).lower())
        rec.recorder.set_custom_data("gait_steps_taken", str(result.steps_taken))
        mcap = rec.recorder.mcap_path
    png = plot_run(
        result,
        bag / "demo.png",
        "biped: pushes (SFPE stepping), then walking ahead and sideways (ICP)",
    )

    rows = outcomes(result, pushes, walk_start)
    print(f"\n{'push':>4}  {'t [s]':>5}  {'direction':>9}  {'impulse':>10}  {'Δv [m/s]':>8}  "
          f"{'response':<14}  survived")  # fmt: skip
    for i, o in enumerate(rows, start=1):
        response = o.response
        ok = "n/a (fallen)" if o.survived is None else ("yes" if o.survived else "NO")
        print(
            f"{i:>4}  {o.push.time:5.1f}  {o.push.direction_deg:7.0f} °  "
            f"{o.push.impulse:6.1f} N·s  {o.push.impulse / estimator.robot.mass:8.2f}  "
            f"{response:<14}  {ok}"
        )
    for what, t0, t1, axis in (
        (f"walking at {WALK_SPEED} m/s", walk_start, walk_start + walk_time, 0),
        (f"walking sideways (left) at {SIDE_SPEED} m/s", side_start, side_start + side_time, 1),
    ):
        print(f"\n{what} for {t1 - t0} s: {walk_summary(result, t0, t1, axis)}", end="")
    print()
    print(f"outcome: {'survived' if result.survived else 'fell'}, {result.steps_taken} steps, "
          f"wall time {result.wall_time:.1f} s")  # fmt: skip
    print(landing_summary(result.landing_errors))
    print(f"bag:  {mcap}\nplot: {png}")
    return 0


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


def print_states(states: Path) -> int:
    """Print the balance points of every bundled state; return 0."""
    import mujoco
    import numpy as np
    import yaml

    from balance_estimators.robot import mujoco_to_pinocchio
    from balance_estimators.suite import ESTIMATORS, estimator_from_yaml

    spec = yaml.safe_load(states.read_text())
    model_path = ROOT / "sim_bridge" / "models" / f"{spec['model']}.xml"
    estimator = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    model = mujoco.MjModel.from_xml_path(str(model_path))
    data = mujoco.MjData(model)
    key = model.key(spec["keyframe"]).id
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
    """Console entry point: the simulation demo (default) or ``--states``; returns 0."""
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
        return print_states(args.states)
    return run_demo(args.out, args.quick)


if __name__ == "__main__":
    sys.exit(main())

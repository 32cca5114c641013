"""In-process lockstep runner: simulator + estimator suite + gait state machine + IK.

`run(scenario)` builds a `sim_bridge.Simulation`, a `BalanceEstimator` (all balance points from
the ground-truth state) and a `BalanceController`, then alternates, every control period,

    measure (q, v, contacts) → estimate (ICP … SFPE) → state machine → IK → servo command
    → step the physics `control_period / timestep` times,

with no DDS in between. Pushes are scheduled on the simulator (by time, or on the first entry
into Swing after a time, for pushes "mid-swing while walking"). The result is a frozen
`RunResult` with time series at the control rate, the footsteps, the pushes and whether the
robot stayed up. Tests, the demo and the push campaign (`campaign.py`) call this.

A fall is declared when the COM drops below ``fall_height_ratio`` of its initial height or a
body other than the feet touches the ground.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.control.momentum_qp import QpParameters
from balance_estimators.control.whole_body_ik import IkParameters
from balance_estimators.errors import BalanceError, describe_error
from balance_estimators.gait.controller import BalanceController, FootContactSample
from balance_estimators.gait.feet import Foot
from balance_estimators.gait.state_machine import FootGeometry, GaitParameters, ReferenceSample
from balance_estimators.gait.targets import GaitState
from balance_estimators.robot import load_robot, mujoco_to_pinocchio
from balance_estimators.suite import WALKING_SWING_LEG, BalanceEstimator, EstimatorConfig
from balance_estimators.support_polygon import sole_points_from_mjcf

__all__ = ["Push", "RunResult", "Scenario", "run"]

FloatArray = NDArray[np.float64]
POINTS = ("icp", "dcm", "fpe3d", "gfpe", "sfpe")
SWING_FEET = ("any", "left", "right")


@dataclass(frozen=True)
class Push:
    """An external push on a body.

    Attributes:
        time: start time [s] (or the earliest time, with ``during="swing"``).
        force: world-frame force [N].
        duration: [s].
        body: body name (default the torso).
        point: application point in the body frame [m].
        during: "time" = at ``time``; "swing" = at the first Swing entry after ``time``.
        swing_foot: with ``during="swing"``, only a Swing of this foot ("left", "right";
            "any" = whichever swings first): pushing toward the stance side and toward the
            swing side are different tests, and the first swing after ``time`` alternates
            between the feet as ``time`` or the gait changes.
        delay: with ``during="swing"``, the push starts this long after the Swing entry [s]
            (≥ 0; 0 = at the entry). Walking at 0.1 m/s Lift, Swing and Drop last about
            0.055, 0.06 and 0.06 s, so a 0.1 s push at the entry spans the middle of the
            foot's flight and one 0.06 s later falls in Drop (the thesis's failure mode of
            section 3.3.1: pushed away from the point while the foot drops).
    """

    time: float
    force: tuple[float, float, float]
    duration: float = 0.1
    body: str = "torso"
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    during: str = "time"
    swing_foot: str = "any"
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.during not in ("time", "swing"):
            raise ValueError(f'push "during" must be "time" or "swing"; got "{self.during}"')
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"push delay must be a finite time ≥ 0 s; got {self.delay!r}")
        if self.delay > 0.0 and self.during != "swing":
            raise ValueError('push delay is for during="swing" (a timed push sets its time)')
        if self.swing_foot not in SWING_FEET:
            raise ValueError(
                f"push swing_foot must be one of {list(SWING_FEET)}; got {self.swing_foot!r}"
            )

    @property
    def impulse(self) -> FloatArray:
        """F·T [N·s]."""
        return np.asarray(self.force, dtype=float) * self.duration


@dataclass(frozen=True)
class Scenario:
    """What to simulate.

    Attributes:
        model: bundled model name ("biped") or MJCF path.
        keyframe: reset keyframe.
        duration: simulated time [s].
        pushes: pushes to apply.
        cmd_vel: piecewise-constant walking command: (t_start, vx, vy) or (t_start, vx, vy,
            wz) entries [s, m/s, rad/s] (heading frame, see `GaitInputs.cmd_vel`).
        reference: stepping reference ("sfpe", "fpe3d", "icp").
        stepping: False = leaning only.
        control_period: controller period [s] (a multiple of the physics step).
        gait: extra GaitParameters overrides (flat names, as in config/gait.yaml).
        ik: extra IkParameters overrides.
        fall_height_ratio: COM height fraction below which the robot has fallen.
        stop_on_fall: end the run at the fall.
        stop_on_error: a BalanceError or OSError raised during a tick (the physics, the
            estimator, the controller, a recording simulation's bag writer) ends the run
            there and `run` returns what it computed so far with ``RunResult.error`` (and
            ``survived`` false) instead of raising.
        angular_momentum: SFPE momentum model ("measured" or "thesis", see
            :mod:`balance_estimators.sfpe`). "measured" by default: the thesis's rigid-body
            k^γ = (I^γ_C + m l² sin²θ) γ (eq. 4.2) assumes the body yaws with the azimuth rate
            γ = v_φ / ρ, which diverges as C passes near the vertical of Â0 in single support
            (ρ → 0): measured on the biped, ½ I^γ_C γ² reached +24 J of fictitious energy
            (E0 − m g l0 from +0.5 to +25 J within 0.15 s), so Ŝ collapsed onto Â0 (α = α_lo)
            and jumped 0.2–0.3 m between ticks. The measured k_A is continuous.
        swing_leg: the momentum the balance points see in single support ("moving", the
            thesis, or "locked", see `EstimatorConfig.swing_leg`). Locked, the SFPE walker's
            first step lands 0.4 cm off instead of 6 cm (the SFPE no longer jumps 10 cm ahead
            as the swing leg accelerates) and the three mid-swing grids go 363 → 374 of 384,
            but 20 s walks at 0.27–0.355 m/s fall (3 of 18 walk them) and standing the SFPE
            grid goes 156 → 150 of 176, so "moving" is the default.
        walking_swing_leg: the swing-leg model of the points the gait uses while a straight
            walk is commanded (`GaitInputs.walking_estimates`; config/estimator.yaml
            ``momentum.walking_swing_leg``; one model, or one per estimator as parsed by
            `balance_estimators.suite.parse_swing_leg`); "" or ``swing_leg``: the same points
            throughout. "lateral" (the lifted leg's sideways linear momentum removed): at
            0.1 m/s 10.5 N·s pushed 0.03 / 0.06 s into the swing 38 / 38 → 43 / 43 of 48 and
            the mid-swing grids 363 → 374 of 384, 20 s walks at 0.3 m/s unchanged. Default
            `WALKING_SWING_LEG`, "lateral,sfpe=locked": the SFPE's point with the leg locked
            (the SFPE walker: 61 → 67 of those 72 cells, 184 → 186 of the grids' 192).
        controller: "ik" (IK + static feed-forward) or "qp" (momentum QP torques).
        qp: QpParameters overrides (dt follows the control period).
    """

    model: str = "biped"
    keyframe: str = "standing"
    duration: float = 3.0
    pushes: tuple[Push, ...] = ()
    cmd_vel: tuple[tuple[float, ...], ...] = ()
    reference: str = "sfpe"
    stepping: bool = True
    control_period: float = 0.005
    gait: tuple[tuple[str, Any], ...] = ()
    ik: tuple[tuple[str, Any], ...] = ()
    fall_height_ratio: float = 0.7
    stop_on_fall: bool = True
    stop_on_error: bool = False
    angular_momentum: str = "measured"
    swing_leg: str = "moving"
    walking_swing_leg: str = WALKING_SWING_LEG
    controller: str = "qp"
    qp: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        for entry in self.cmd_vel:
            if len(entry) not in (3, 4):
                raise ValueError(
                    "cmd_vel entries must be (t_start, vx, vy) or (t_start, vx, vy, wz); "
                    f"got {entry!r}"
                )

    def command_at(self, t: float) -> FloatArray:
        """cmd_vel (vx, vy, wz) in force at time t [m/s, rad/s]."""
        v = np.zeros(3)
        for t0, *command in sorted(self.cmd_vel):
            if t >= t0:
                v = np.zeros(3)
                v[: len(command)] = command
        return v


@dataclass(frozen=True)
class RunResult:
    """Time series of one run (control rate) and its outcome.

    Attributes:
        scenario: what was run.
        time: (n,) [s].
        states: state name per tick.
        stance: stance foot label per tick ("left", "right", "none").
        com, com_velocity: (n, 3) measured [m, m/s].
        points: balance points by name (n, 3) [m]; "reference" is the filtered one.
        tracking_point: (n, 3) [m].
        com_target: (n, 3) [m].
        left_foot, right_foot: (n, 3) measured sole centres [m].
        foot_yaw: (n, 2) measured (left, right) sole headings [rad].
        ik_status: (n,) IkStatus flags.
        contacts: (n, 2) measured (left, right) foot contact.
        realigning: (n,) a voluntary step back to the reset stance is under way.
        footsteps: (time [s], foot label, sole centre (3,) [m]) per completed step.
        realign_footsteps: the same for the voluntary steps back to the reset stance.
        landing_errors: (steps, 2) per footstep, the sole centre at touchdown minus where the
            foot was sent (the Drop target; the swing target if it touched down in Swing),
            x and y [m]: how well the whole-body controller placed the feet.
        pushes: the pushes actually applied: (start time [s], force (3,) [N], duration [s]).
        survived: the robot did not fall.
        fell_at: fall time [s] or None.
        steps_taken: completed steps (recovery and walking; realigning steps apart).
        final_state: state name at the end.
        wall_time: [s].
        turn_steps: of ``steps_taken``, the steps of turning on the spot.
        error: with ``Scenario.stop_on_error``, the error that ended the run (type: message),
            else None; error_at: its simulation time [s].
    """

    scenario: Scenario
    time: FloatArray
    states: tuple[str, ...]
    stance: tuple[str, ...]
    com: FloatArray
    com_velocity: FloatArray
    points: dict[str, FloatArray]
    tracking_point: FloatArray
    com_target: FloatArray
    left_foot: FloatArray
    right_foot: FloatArray
    foot_yaw: FloatArray
    ik_status: NDArray[np.int64]
    contacts: NDArray[np.bool_]
    realigning: NDArray[np.bool_]
    footsteps: tuple[tuple[float, str, FloatArray], ...]
    realign_footsteps: tuple[tuple[float, str, FloatArray], ...]
    landing_errors: FloatArray
    pushes: tuple[tuple[float, FloatArray, float], ...]
    survived: bool
    fell_at: float | None
    steps_taken: int
    final_state: str
    wall_time: float
    turn_steps: int = 0
    error: str | None = None
    error_at: float | None = None

    @property
    def state_sequence(self) -> list[str]:
        """States in order of entry, consecutive repeats removed."""
        out: list[str] = []
        for s in self.states:
            if not out or out[-1] != s:
                out.append(s)
        return out

    @property
    def ended_standing(self) -> bool:
        """Survived, in Stand at the end, COM nearly at rest (|v| < 0.05 m/s)."""
        return (
            self.survived
            and self.final_state == GaitState.STAND.value
            and float(np.linalg.norm(self.com_velocity[-1])) < 0.05
        )

    @property
    def came_to_rest(self) -> bool:
        """Survived and came to rest after the pushes: ended standing at rest, or took a
        step back to the reset stance after them (the machine starts one only after
        standing at rest for ``realign_delay``), which may still be under way at the end."""
        if not self.survived:
            return False
        if self.ended_standing:
            return True
        after = max((t + d for t, _, d in self.pushes), default=-np.inf)
        return bool(np.any(self.realigning & (self.time >= after)))

    def distance_travelled(self) -> float:
        """Horizontal COM displacement from start to end [m]."""
        return float(np.linalg.norm(self.com[-1, :2] - self.com[0, :2]))


def _samples(est: Any) -> dict[str, ReferenceSample]:
    """The state machine's view of a `BalanceEstimateResult`: POINTS by name."""
    return {
        name: ReferenceSample(
            np.asarray(getattr(est, name).point, dtype=float),
            bool(getattr(est, name).valid),
            bool(getattr(est, name).step_needed),
        )
        for name in POINTS
    }


def _geometry(path: Path, body: str) -> FootGeometry:
    return FootGeometry(np.asarray(sole_points_from_mjcf(path, body), dtype=float))


def run(scenario: Scenario, sim: Any = None) -> RunResult:
    """Simulate `scenario` in lockstep and return its `RunResult` (see the module docstring).

    Args:
        scenario: what to run.
        sim: an existing `sim_bridge.Simulation` to reuse (it is reset), or None.
    """
    import time as _time

    from sim_bridge.sim import Simulation

    t_wall = _time.perf_counter()
    if sim is None:
        sim = Simulation(scenario.model, keyframe=scenario.keyframe, viewer=False)
    else:
        sim.reset(scenario.keyframe)
    robot = load_robot(sim.path)
    feet = ("left_foot", "right_foot")
    suite = BalanceEstimator(
        robot,
        EstimatorConfig(
            angular_momentum=scenario.angular_momentum,  # type: ignore[arg-type]
            swing_leg=scenario.swing_leg,  # type: ignore[arg-type]
        ),
    )
    walk_suite = suite.with_swing_leg(scenario.walking_swing_leg)
    gait_values = dict(scenario.gait)
    gait_values.setdefault("reference", scenario.reference)
    gait_values.setdefault("stepping_enabled", scenario.stepping)
    gait = GaitParameters.from_mapping(gait_values)
    every = max(1, round(scenario.control_period / sim.timestep))
    ik = IkParameters(dt=every * sim.timestep, **dict(scenario.ik))
    qp = QpParameters.from_mapping({"dt": ik.dt, **dict(scenario.qp)})
    controller = BalanceController(
        robot,
        _geometry(sim.path, feet[0]),
        _geometry(sim.path, feet[1]),
        gait,
        ik,
        controller=scenario.controller,
        qp=qp,
    )
    if list(sim.joint_names) != list(controller.joint_names):
        raise ValueError(
            f"simulator joints {sim.joint_names} differ from the model's {controller.joint_names}"
        )
    pending = sorted(scenario.pushes, key=lambda p: p.time)
    applied: list[tuple[float, FloatArray, float]] = []
    for p in pending:
        if p.during == "time":
            sim.apply_push(p.body, p.force, p.point, p.duration, start_time=p.time)
            applied.append((p.time, np.asarray(p.force, dtype=float), p.duration))
    swing_pushes = [p for p in pending if p.during == "swing"]

    rows: dict[str, list[Any]] = {
        k: []
        for k in (
            "t",
            "state",
            "stance",
            "com",
            "vcom",
            "track",
            "ctgt",
            "left",
            "right",
            "yaw",
            "ik",
            "reference",
            "contact",
            "realigning",
            *POINTS,
        )
    }
    n_ticks = max(1, round(scenario.duration / (every * sim.timestep)))
    com0: float | None = None
    fell_at: float | None = None
    last_state = GaitState.STAND.value
    error: str | None = None
    error_at: float | None = None
    for _ in range(n_ticks):
        try:
            t = sim.time
            st = mujoco_to_pinocchio(robot, sim.data.qpos, sim.data.qvel)
            contacts = sim.contacts()
            lf, rf = contacts.foot(feet[0]), contacts.foot(feet[1])
            samples = {
                Foot.LEFT: FootContactSample(lf.in_contact, lf.normal_force, lf.cop),
                Foot.RIGHT: FootContactSample(rf.in_contact, rf.normal_force, rf.cop),
            }
            cop = contacts.cop if bool(np.any(contacts.in_contact)) else None
            feet_down = (lf.in_contact, rf.in_contact)
            est = suite.estimate(st.q, st.v, feet_down, cop)
            estimates = _samples(est)
            walking_estimates = None
            if walk_suite is not None:
                walk = walk_suite.reestimate(est, st.q, st.v, feet_down, cop)
                walking_estimates = estimates if walk is est else _samples(walk)
            cmd = controller.step(
                t, st.q, st.v, samples, cop, estimates, scenario.command_at(t), walking_estimates
            )
            sim.set_command(cmd.positions, cmd.joint_names, cmd.velocities, cmd.efforts)
            tg = cmd.targets
            if tg.state is GaitState.SWING and last_state != GaitState.SWING.value:
                swinging = tg.swing_foot.label
                for p in [
                    p for p in swing_pushes if t >= p.time and p.swing_foot in ("any", swinging)
                ]:
                    start = t + p.delay if p.delay > 0.0 else None
                    rec = sim.apply_push(p.body, p.force, p.point, p.duration, start_time=start)
                    at = t if start is None else rec.start_time
                    applied.append((at, np.asarray(p.force, dtype=float), p.duration))
                    swing_pushes.remove(p)
            last_state = tg.state.value
        except (BalanceError, OSError) as exc:
            if not scenario.stop_on_error:
                raise
            error, error_at = describe_error(exc), float(sim.time)
            break
        if com0 is None:
            com0 = float(cmd.com[2])
        rows["t"].append(t)
        rows["state"].append(tg.state.value)
        rows["stance"].append(tg.stance_foot.label)
        rows["com"].append(cmd.com)
        rows["vcom"].append(cmd.com_velocity)
        rows["track"].append(tg.tracking_point)
        rows["ctgt"].append(tg.com_position)
        rows["left"].append(cmd.left.centre)
        rows["right"].append(cmd.right.centre)
        rows["yaw"].append((cmd.left.yaw, cmd.right.yaw))
        rows["ik"].append(int(cmd.ik.status))
        rows["contact"].append((bool(lf.in_contact), bool(rf.in_contact)))
        rows["realigning"].append(tg.status == "realigning")
        rows["reference"].append(tg.reference_point)
        for name in POINTS:
            rows[name].append(estimates[name].point)
        fallen = (
            cmd.com[2] < scenario.fall_height_ratio * com0
            or float(np.linalg.norm(contacts.other_force)) > 1.0
        )
        if fallen and fell_at is None:
            fell_at = t
            if scenario.stop_on_fall:
                break
        try:
            sim.step(every)
        except (BalanceError, OSError) as exc:
            if not scenario.stop_on_error:
                raise
            error, error_at = describe_error(exc), float(sim.time)
            break
    footsteps = tuple((t, f.label, c) for t, f, c in controller.gait.footsteps)
    realign = tuple((t, f.label, c) for t, f, c in controller.gait.realign_footsteps)
    return RunResult(
        scenario=scenario,
        time=np.asarray(rows["t"], dtype=float),
        states=tuple(rows["state"]),
        stance=tuple(rows["stance"]),
        com=np.asarray(rows["com"], dtype=float),
        com_velocity=np.asarray(rows["vcom"], dtype=float),
        points={k: np.asarray(rows[k], dtype=float) for k in ("reference", *POINTS)},
        tracking_point=np.asarray(rows["track"], dtype=float),
        com_target=np.asarray(rows["ctgt"], dtype=float),
        left_foot=np.asarray(rows["left"], dtype=float),
        right_foot=np.asarray(rows["right"], dtype=float),
        foot_yaw=np.asarray(rows["yaw"], dtype=float),
        ik_status=np.asarray(rows["ik"], dtype=np.int64),
        contacts=np.asarray(rows["contact"], dtype=bool).reshape(-1, 2),
        realigning=np.asarray(rows["realigning"], dtype=bool),
        footsteps=footsteps,
        realign_footsteps=realign,
        landing_errors=np.asarray(controller.gait.landing_errors, dtype=float).reshape(-1, 2),
        pushes=tuple(applied),
        survived=fell_at is None and error is None,
        fell_at=fell_at,
        steps_taken=controller.gait.steps_taken,
        final_state=rows["state"][-1] if rows["state"] else last_state,
        wall_time=_time.perf_counter() - t_wall,
        turn_steps=controller.gait.turn_steps,
        error=error,
        error_at=error_at,
    )


def _as_pairs(values: dict[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted((values or {}).items()))


def scenario(
    *,
    pushes: Sequence[Push] = (),
    gait: dict[str, Any] | None = None,
    ik: dict[str, Any] | None = None,
    qp: dict[str, Any] | None = None,
    **kwargs: Any,
) -> Scenario:
    """Convenience constructor taking dicts for the parameter overrides."""
    return Scenario(
        pushes=tuple(pushes), gait=_as_pairs(gait), ik=_as_pairs(ik), qp=_as_pairs(qp), **kwargs
    )


__all__ += ["scenario"]

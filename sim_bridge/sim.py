"""In-process MuJoCo simulation of a bundled biped: lockstep stepping, servos, pushes, truth.

Conventions (SI units; world frame z up, gravity −z):

* **Joints** are the model's hinge joints in MJCF (tree) order, the same order as
  ``balance_estimators.robot.Robot.joint_names``. ``JointStates.efforts`` are the servo
  torques (``qfrc_actuator``) applied during the last step, N·m.
* **Floating base** (:class:`BaseState`) is MuJoCo's free joint of ``pelvis``: position of the
  pelvis frame origin (m, world), orientation quaternion (w, x, y, z) rotating pelvis→world,
  **linear velocity of the origin in the WORLD frame** (m/s) and **angular velocity in the
  BODY (pelvis) frame** (rad/s). ``BaseState.linear_velocity_body`` = Rᵀ v gives the twist
  of nav_msgs/Odometry, whose twist is expressed in ``child_frame_id`` (REP 105).
* **Contacts** (:mod:`sim_bridge.contacts`) are the forces that acted over the last step.
* **Time**: after ``n`` steps ``step_count == n`` and ``time == n·timestep`` (s), exactly;
  :meth:`Simulation.time_ns` is the same time in whole ns (ROS stamps).
* **Instability**: when MuJoCo finds a NaN, Inf or huge value in qpos, qvel, qacc or ctrl
  during a step (``data.warning`` BADQPOS/BADQVEL/BADQACC/BADCTRL; e.g. 10 kN at a 1 m
  lever on the biped's 0.8 kg hip roll link), it warns and, except for ctrl, silently resets ``data`` to qpos0 at time 0 and
  steps on. :meth:`Simulation.step` checks those counters after every MuJoCo call and raises
  :class:`SimError` naming what happened; the simulation then refuses to step until
  :meth:`Simulation.reset`.

Determinism: with the same model, keyframe, commands and pushes at the same step indices,
two runs give bit-identical ``qpos``/``qvel`` (MuJoCo is deterministic single-threaded; the
Python side adds no randomness and never reads the wall clock in the physics path). Pacing
(:class:`Pacing`) only decides how ``run`` waits between steps, never what is computed.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators._closing import Closing
from balance_estimators.errors import ModelError, SimError, StateError
from sim_bridge.config import SimConfig, load_config
from sim_bridge.contacts import ContactExtractor, Contacts
from sim_bridge.pushes import PushRecord, PushScheduler, ScriptedPush, load_push_script
from sim_bridge.servo import JointCommand, ServoBank, ServoGains, gains_for_joints

__all__ = [
    "MODELS_DIR",
    "BaseState",
    "JointStates",
    "Pacing",
    "RunStats",
    "SimState",
    "Simulation",
    "resolve_model",
]

FloatArray = NDArray[np.float64]
MODELS_DIR = Path(__file__).resolve().parent / "models"
BUNDLED = ("biped", "humanoid")
_NEVER = 2**62
_W = mujoco.mjtWarning
_BADQPOS = int(_W.mjWARN_BADQPOS)
_BADQVEL = int(_W.mjWARN_BADQVEL)
_BADQACC = int(_W.mjWARN_BADQACC)
_BADCTRL = int(_W.mjWARN_BADCTRL)
_INSTABILITY = (
    (_BADQPOS, "QPOS", "DOF"),
    (_BADQVEL, "QVEL", "DOF"),
    (_BADQACC, "QACC", "DOF"),
    (_BADCTRL, "CTRL", "actuator"),
)


class Pacing(StrEnum):
    """How :meth:`Simulation.run` relates simulated time to wall time.

    LOCKSTEP: the caller is the clock (``step()``); ``run`` does not wait, like FAST. The ROS
    node uses it to step only when asked. FAST: as fast as possible. REALTIME: sleep so that
    simulated time advances ``real_time_factor`` times as fast as wall time.
    """

    LOCKSTEP = "lockstep"
    FAST = "fast"
    REALTIME = "realtime"


@dataclass(frozen=True)
class BaseState:
    """Ground-truth floating base (see the module docstring for frames).

    Attributes:
        position: pelvis origin, m, world.
        orientation: unit quaternion (w, x, y, z), pelvis → world.
        linear_velocity: velocity of the pelvis origin, m/s, WORLD frame.
        angular_velocity: angular velocity of the pelvis, rad/s, BODY frame.
    """

    position: FloatArray
    orientation: FloatArray
    linear_velocity: FloatArray
    angular_velocity: FloatArray

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix R (3×3), pelvis → world."""
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, self.orientation)
        return R.reshape(3, 3)

    @property
    def orientation_xyzw(self) -> FloatArray:
        """The orientation as (x, y, z, w) (ROS, Pinocchio order)."""
        w, x, y, z = self.orientation
        return np.array([x, y, z, w])

    @property
    def linear_velocity_body(self) -> FloatArray:
        """Rᵀ v: velocity of the pelvis origin in the BODY frame, m/s (Odometry twist)."""
        return self.rotation.T @ self.linear_velocity

    @property
    def angular_velocity_world(self) -> FloatArray:
        """R ω: angular velocity in the WORLD frame, rad/s."""
        return self.rotation @ self.angular_velocity


@dataclass(frozen=True)
class JointStates:
    """Joint positions (rad), velocities (rad/s) and servo efforts (N·m), model order."""

    names: tuple[str, ...]
    positions: FloatArray
    velocities: FloatArray
    efforts: FloatArray


@dataclass(frozen=True)
class SimState:
    """Everything the simulation exposes about one instant.

    Attributes:
        time: simulation time, s.
        step: number of steps since the last reset.
        base: floating-base ground truth.
        joints: joint states.
        contacts: foot contacts of the last step.
    """

    time: float
    step: int
    base: BaseState
    joints: JointStates
    contacts: Contacts


@dataclass(frozen=True)
class RunStats:
    """Outcome of :meth:`Simulation.run`.

    Attributes:
        steps: steps taken.
        sim_time: simulated seconds advanced, s.
        wall_time: wall-clock seconds spent, s.
        real_time_factor: sim_time / wall_time.
        max_lag: largest amount by which the simulation trailed its real-time schedule, s
            (0 unless pacing is REALTIME).
    """

    steps: int
    sim_time: float
    wall_time: float
    real_time_factor: float
    max_lag: float


def resolve_model(model: str | Path) -> Path:
    """Path of a bundled model name (``biped``, ``humanoid``) or of an MJCF file.

    Raises:
        ModelError: neither a bundled name nor an existing file.
    """
    if isinstance(model, str) and model in BUNDLED:
        return MODELS_DIR / f"{model}.xml"
    p = Path(model)
    if not p.is_file():
        raise ModelError(
            f"model {str(model)!r} is neither a bundled model {list(BUNDLED)} nor an MJCF file"
        )
    return p


def _display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Simulation(Closing):
    """A MuJoCo simulation of one robot with PD servos, pushes and ground-truth outputs.

    Args:
        model: bundled model name or MJCF path (default: ``config.model``).
        config: parameters (default: ``config/sim_bridge.yaml``).
        timestep: physics step Δt, s (default: ``config.timestep``, 1 ms).
        keyframe: keyframe to reset to; ``""`` = qpos0 (default: ``config.keyframe``).
        gains: servo gain groups (default: ``config.servo[<model name>]``).
        viewer: open a passive MuJoCo viewer; ignored with a warning without a display.

    Raises:
        ModelError: the model cannot be loaded or has no free-joint root.
        ConfigError: servo gains missing or invalid.
        SimError: unknown keyframe or timestep out of [1e-4, 1e-2] s.
    """

    def __init__(
        self,
        model: str | Path | None = None,
        *,
        config: SimConfig | None = None,
        timestep: float | None = None,
        keyframe: str | None = None,
        gains: dict[str, ServoGains] | None = None,
        viewer: bool | None = None,
    ) -> None:
        self.config = config if config is not None else load_config()
        path = resolve_model(model if model is not None else self.config.model)
        try:
            self.model = mujoco.MjModel.from_xml_path(str(path))
        except (ValueError, RuntimeError) as exc:
            raise ModelError(f"MuJoCo could not load {path}: {exc}") from None
        m = self.model
        self.path = path
        self.name = path.stem
        if m.njnt == 0 or m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise ModelError(f"{path}: expected a free joint on the root body (floating base)")
        dt = self.config.timestep if timestep is None else float(timestep)
        if not (math.isfinite(dt) and 1e-4 <= dt <= 1e-2):
            raise SimError(f"timestep must be in [1e-4, 1e-2] s; got {dt!r}")
        m.opt.timestep = dt
        self.data = mujoco.MjData(m)
        self._warn = self.data.warning.number  # live view of MuJoCo's warning counters
        self._failure: str | None = None  # why stepping is refused until reset()
        self._scratch = mujoco.MjData(m)
        self._root = int(m.jnt_bodyid[0])
        joints = [j for j in range(1, m.njnt) if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
        self.joint_names: tuple[str, ...] = tuple(m.joint(j).name for j in joints)
        qadr = np.array([m.jnt_qposadr[j] for j in joints], dtype=np.int64)
        vadr = np.array([m.jnt_dofadr[j] for j in joints], dtype=np.int64)
        n = len(joints)
        contiguous = np.array_equal(qadr, np.arange(7, 7 + n)) and np.array_equal(
            vadr, np.arange(6, 6 + n)
        )
        self._qsel: slice | NDArray[np.int64] = slice(7, 7 + n) if contiguous else qadr
        self._vsel: slice | NDArray[np.int64] = slice(6, 6 + n) if contiguous else vadr
        self.body_names: tuple[str, ...] = tuple(m.body(b).name for b in range(1, m.nbody))
        self.keyframes: tuple[str, ...] = tuple(m.key(k).name for k in range(m.nkey))
        self.total_mass = float(m.body_subtreemass[self._root])
        kp, kd = gains_for_joints(
            self.joint_names, gains if gains is not None else self.config.gains_for(self.name)
        )
        self._servo = ServoBank(m, self.joint_names, kp, kd)
        self._contacts = ContactExtractor(m, self.config.feet, self.config.contact_threshold)
        self._foot_ids = frozenset(int(m.body(f).id) for f in self.config.feet)
        self._pushes = PushScheduler(m)
        self._script: list[ScriptedPush] = []
        self._step = 0
        self._contacts_at = -1  # step count at which _contacts_val was extracted
        self._contacts_val: Contacts | None = None
        self._viewer: Any = None
        self._keyframe = self.config.keyframe if keyframe is None else keyframe
        if self.config.push_script:
            self._script = load_push_script(self.config.push_script)
        self.reset(self._keyframe)
        want_viewer = self.config.viewer if viewer is None else viewer
        if want_viewer:
            self.open_viewer()

    # ------------------------------------------------------------------ lifecycle
    def reset(self, keyframe: str | None = None) -> None:
        """Reset to ``keyframe`` (default: the constructor's), at rest, time 0, step 0.

        The servos hold the keyframe's joint positions with zero velocity target and the
        static torques (:meth:`static_torques`) as feed-forward, so a keyframe that is in
        static equilibrium starts exactly at rest (no PD sag transient). API pushes are
        forgotten; the push script is scheduled again.

        Raises:
            SimError: unknown keyframe (the message lists the model's keyframes).
        """
        m, d = self.model, self.data
        key = self._keyframe if keyframe is None else keyframe
        if key and key not in self.keyframes:
            raise SimError(
                f'keyframe "{key}" is not in {self.path.name}; keyframes: {list(self.keyframes)}'
            )
        if key:
            mujoco.mj_resetDataKeyframe(m, d, self.keyframes.index(key))
        else:
            mujoco.mj_resetData(m, d)
        self._keyframe = key
        d.qvel[:] = 0.0
        self._warn[:] = 0
        self._failure = None
        self._step = 0
        self._contacts_at = -1
        self._pushes.clear()
        d.xfrc_applied[:] = 0.0
        self._servo.set_command(d, None, d.qpos[self._qsel], efforts=self.static_torques())
        mujoco.mj_forward(m, d)
        for p in self._script:
            self._pushes.schedule(
                p.body, p.force, p.point, p.duration, self._step_of(p.time), "script"
            )

    def forward(self) -> None:
        """Recompute derived quantities after editing ``data.qpos``/``qvel`` by hand.

        Runs ``mj_forward`` (kinematics, contacts, constraint forces of the current state)
        and drops the cached contacts; time and step count are unchanged.
        """
        mujoco.mj_forward(self.model, self.data)
        self._contacts_at = -1

    def close(self) -> None:
        """Close the viewer, if open."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ------------------------------------------------------------------ clock
    @property
    def timestep(self) -> float:
        """Physics step Δt, s."""
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulation time = step_count · timestep, s (exact; MuJoCo's ``data.time`` sums Δt)."""
        return self._step * float(self.model.opt.timestep)

    @property
    def step_count(self) -> int:
        """Steps since the last reset."""
        return self._step

    def time_ns(self, step: int | None = None) -> int:
        """Simulation time of ``step`` (default: the current one) in whole ns:
        ``round(step · timestep · 1e9)``, the stamp of everything the ROS node publishes."""
        k = self._step if step is None else step
        return round(k * float(self.model.opt.timestep) * 1e9)

    @property
    def failure(self) -> str | None:
        """Why :meth:`step` refuses to run (the instability it raised), None after reset."""
        return self._failure

    def _step_of(self, t: float) -> int:
        """First step index whose start time is ≥ t (s), with a 1e-9 step tolerance."""
        return max(self._step, math.ceil(t / self.timestep - 1e-9))

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (lockstep: returns when they are done).

        Steps without an active push run as one ``mj_step(nstep=k)`` call; a pushed step is
        ``mj_step1`` → push forces from the fresh kinematics → ``mj_step2``.

        Raises:
            SimError: ``n`` is not a positive integer; or MuJoCo went unstable during these
                steps (see the module docstring): the steps count as taken, and every later
                ``step`` raises too until :meth:`reset`.
        """
        p = self._pushes
        w = self._warn
        if (
            n == 1 and type(n) is int and p.idle_until > self._step and self._failure is None
        ):  # fast path: no push event
            mujoco.mj_step(self.model, self.data)
            self._step += 1
            if w[_BADQACC] or w[_BADCTRL] or w[_BADQVEL] or w[_BADQPOS]:
                self._fail(1)
            return
        if not isinstance(n, int | np.integer) or isinstance(n, bool) or n < 1:
            raise SimError(f"step count must be a positive integer; got {n!r}")
        if self._failure is not None:
            raise SimError(f"{self._failure}; call reset() before stepping again")
        m, d = self.model, self.data
        end = self._step + int(n)
        while self._step < end:
            if p.next_event <= self._step:
                p.update(self._step)
            if p.active:
                mujoco.mj_step1(m, d)
                p.apply(d)
                mujoco.mj_step2(m, d)
                self._step += 1
                k = 1
            else:
                p.apply(d)  # clears xfrc_applied once after the last push ended
                k = min(end, p.next_event) - self._step
                mujoco.mj_step(m, d, k)
                self._step += k
            if w[_BADQACC] or w[_BADCTRL] or w[_BADQVEL] or w[_BADQPOS]:
                self._fail(k)

    def _fail(self, k: int) -> None:
        """Raise the SimError of an instability MuJoCo flagged during the last ``k`` steps;
        clear its counters (its auto-reset leaves 1, so a later one would not show as a
        change) and refuse further steps until reset()."""
        w = self.data.warning
        what = [
            f"{name} at {unit} {int(w[i].lastinfo)}"
            for i, name, unit in _INSTABILITY
            if w[i].number
        ]
        first = self._step - k + 1
        span = f"step {self._step}" if k == 1 else f"steps {first}..{self._step}"
        dt = self.timestep
        pushes = [
            f"{r.body} {np.linalg.norm(r.force):g} N"
            for r in self._pushes.records
            if r.start_step < self._step and r.start_step + r.num_steps >= first
        ]
        msg = (
            f"MuJoCo went unstable at t = {(first - 1) * dt:.6g}..{self._step * dt:.6g} s "
            f"({span}): NaN, Inf or huge value in {', '.join(what)}"
        )
        if w[_BADCTRL].number:
            msg += "; MuJoCo ignored every actuator control"
        if w[_BADQACC].number or w[_BADQVEL].number or w[_BADQPOS].number:
            msg += "; MuJoCo reset its data to qpos0 (data.time no longer matches)"
        if pushes:
            msg += f"; pushes acting: {', '.join(pushes)}"
        self._warn[:] = 0
        self._failure = msg
        raise SimError(msg + "; the run is lost: call reset()")

    def run(
        self,
        duration: float,
        pacing: Pacing | str = Pacing.FAST,
        callback: Callable[[Simulation], None] | None = None,
        every: int = 1,
        real_time_factor: float | None = None,
    ) -> RunStats:
        """Advance ``duration`` simulated seconds, calling ``callback(self)`` every ``every`` steps.

        Args:
            duration: simulated time, s (> 0; rounded to whole steps).
            pacing: see :class:`Pacing`.
            callback: called after every ``every`` steps (e.g. to publish).
            every: steps between callbacks (≥ 1).
            real_time_factor: REALTIME speed (default: ``config.real_time_factor``).

        Raises:
            SimError: non-positive/NaN duration, bad ``every`` or pacing.
        """
        if not (
            isinstance(duration, int | float)
            and not isinstance(duration, bool)
            and math.isfinite(duration)
            and duration > 0
        ):
            raise SimError(f"run duration must be a finite number of seconds > 0; got {duration!r}")
        if not isinstance(every, int) or isinstance(every, bool) or every < 1:
            raise SimError(f"every must be a positive integer; got {every!r}")
        try:
            mode = Pacing(pacing)
        except ValueError:
            raise SimError(
                f"pacing must be one of {[p.value for p in Pacing]}; got {pacing!r}"
            ) from None
        rtf = self.config.real_time_factor if real_time_factor is None else float(real_time_factor)
        if not (math.isfinite(rtf) and rtf > 0):
            raise SimError(f"real_time_factor must be > 0; got {rtf!r}")
        total = max(1, round(duration / self.timestep))
        done = 0
        lag = 0.0
        t0 = time.perf_counter()
        next_sync = t0
        while done < total:
            k = min(every, total - done)
            self.step(k)
            done += k
            if callback is not None:
                callback(self)
            now = time.perf_counter()
            if self._viewer is not None and now >= next_sync:
                self._viewer.sync()
                next_sync = now + 1.0 / 60.0
            if mode is Pacing.REALTIME:
                ahead = t0 + done * self.timestep / rtf - now
                if ahead > 0.0:
                    time.sleep(ahead)
                else:
                    lag = max(lag, -ahead)
        wall = time.perf_counter() - t0
        sim_time = done * self.timestep
        return RunStats(done, sim_time, wall, sim_time / wall if wall > 0 else math.inf, lag)

    # ------------------------------------------------------------------ commands
    @property
    def command(self) -> JointCommand:
        """The servo command currently held (model order)."""
        return self._servo.command

    @property
    def torque_limits(self) -> FloatArray:
        """Servo torque limits τ_max per joint, N·m (model order)."""
        return self._servo.torque_limits.copy()

    @property
    def gains(self) -> tuple[FloatArray, FloatArray]:
        """Servo (k_p, k_d) per joint, N·m/rad and N·m·s/rad (model order)."""
        return self._servo.kp.copy(), self._servo.kd.copy()

    def set_command(
        self,
        positions: ArrayLike,
        names: Sequence[str] | None = None,
        velocities: ArrayLike | None = None,
        efforts: ArrayLike | None = None,
        clip_efforts: bool = False,
    ) -> tuple[str, ...]:
        """Set servo targets (see :mod:`sim_bridge.servo` for the PD law and the bounds).

        Args:
            positions: position targets q*, rad, one per name.
            names: joint names (default: all joints in model order). Joints not named keep
                their previous targets.
            velocities: velocity targets q̇*, rad/s (None or empty = 0).
            efforts: feed-forward torques τ_ff, N·m (None or empty = 0).
            clip_efforts: clip the feed-forward to the actuator force range (the ROS node
                does; default off: the servo output is clamped to it anyway).

        Returns:
            What was clipped (one line per value; position targets of limited joints are
            clipped to the joint range), empty if nothing.

        Raises:
            StateError: unknown or repeated names, lengths differing from ``names``, NaN/inf,
                an absurd magnitude (|q*| > 1e4 rad, |q̇*| > 1e3 rad/s, |τ_ff| > 1e6 N·m);
                the previous command stays in force.
        """
        if isinstance(names, str):
            raise StateError(f"names must be a sequence of joint names, not the string {names!r}")
        return self._servo.set_command(
            self.data, names, positions, velocities, efforts, clip_efforts
        )

    def hold(self, feedforward: bool = True) -> None:
        """Command the current joint positions, zero velocity, and (``feedforward``) the
        static torques of the current posture (else zero feed-forward)."""
        tau = self.static_torques() if feedforward else None
        self._servo.set_command(self.data, None, self.data.qpos[self._qsel], efforts=tau)

    def static_torques(self) -> FloatArray:
        """Joint torques (N·m, model order) that hold the current posture still.

        Inverse dynamics (``mj_inverse``) of the current qpos with q̇ = q̈ = 0: gravity
        against the contact forces MuJoCo's soft contacts produce at the current
        penetration. Clipped to the torque limits. Meaningful when the base residual is
        small, i.e. the posture is supported (a keyframe at its contact depth).
        """
        m, s = self.model, self._scratch
        s.qpos[:] = self.data.qpos
        s.qvel[:] = 0.0
        s.qacc[:] = 0.0
        mujoco.mj_inverse(m, s)
        lim = self._servo.torque_limits
        return np.clip(s.qfrc_inverse[self._vsel], -lim, lim)

    # ------------------------------------------------------------------ pushes
    def apply_push(
        self,
        body: str,
        force_world: ArrayLike,
        point_body: ArrayLike = (0.0, 0.0, 0.0),
        duration: float = 0.1,
        start_time: float | None = None,
    ) -> PushRecord:
        """Push ``body`` with a constant world-frame force at a body-frame point.

        Args:
            body: body name (e.g. ``torso``).
            force_world: force F, N, world frame (|F| ≤ 10 kN).
            point_body: application point, m, body frame (≤ 1 m from the body origin).
            duration: T, s (0 < T ≤ 10 s; rounded to whole steps).
            start_time: simulation time of the first pushed step, s (default: the next
                step; must not be in the past).

        Returns:
            The record of the push (also kept in :attr:`pushes`).

        Raises:
            SimError: unknown body, bad force/point/duration, start time in the past; the
                simulation is left exactly as it was.
        """
        if start_time is None:
            start = self._step
        else:
            if not (isinstance(start_time, int | float) and math.isfinite(start_time)):
                raise SimError(f"push start_time must be a finite time in s; got {start_time!r}")
            if start_time < self.time - 1e-9 * self.timestep:
                raise SimError(
                    f"push start_time {start_time} s is before the current time {self.time} s"
                )
            start = self._step_of(float(start_time))
        return self._pushes.schedule(body, force_world, point_body, duration, start)

    def load_pushes(self, script: Sequence[ScriptedPush] | str | Path) -> list[PushRecord]:
        """Schedule a push script (entries or a YAML file) now and after every reset.

        Entries whose time lies before the current time are rejected.

        Raises:
            ConfigError: malformed script file. SimError: an invalid push (nothing scheduled).
        """
        entries = list(load_push_script(script) if isinstance(script, str | Path) else script)
        # validate everything first on a throw-away scheduler so a bad entry schedules nothing
        probe = PushScheduler(self.model)
        for e in entries:
            if e.time < self.time - 1e-9:
                raise SimError(
                    f"scripted push at {e.time} s is before the current time {self.time} s"
                )
            probe.schedule(e.body, e.force, e.point, e.duration, self._step_of(e.time), "script")
        self._script.extend(entries)
        return [
            self._pushes.schedule(
                e.body, e.force, e.point, e.duration, self._step_of(e.time), "script"
            )
            for e in entries
        ]

    @property
    def applied_pushes(self) -> tuple[PushRecord, ...]:
        """Pushes that have started acting (start step < step_count), in order of start."""
        done = [r for r in self._pushes.records if r.start_step < self._step]
        return tuple(sorted(done, key=lambda r: r.start_step))

    @property
    def pushes(self) -> tuple[PushRecord, ...]:
        """Every push accepted since the last reset (applied or scheduled), in order."""
        return tuple(self._pushes.records)

    # ------------------------------------------------------------------ outputs
    def joint_states(self) -> JointStates:
        """Joint positions, velocities and efforts now (model order)."""
        d = self.data
        return JointStates(
            self.joint_names,
            d.qpos[self._qsel].copy(),
            d.qvel[self._vsel].copy(),
            d.qfrc_actuator[self._vsel].copy(),
        )

    def base_state(self) -> BaseState:
        """Ground-truth floating base now (position, quaternion wxyz, v world, ω body)."""
        d = self.data
        q = d.qpos[:7].copy()
        v = d.qvel[:6].copy()
        return BaseState(q[:3], q[3:7], v[:3], v[3:6])

    def contacts(self) -> Contacts:
        """Foot contacts of the last step (cached until the next step)."""
        c = self._contacts_val
        if self._contacts_at != self._step or c is None:
            pushed = bool(self._pushes.applied_bodies & self._foot_ids)
            c = self._contacts_val = self._contacts.extract(self.data, pushed)
            self._contacts_at = self._step
        return c

    def state(self) -> SimState:
        """Snapshot of time, step, base, joints and contacts."""
        return SimState(
            self.time, self._step, self.base_state(), self.joint_states(), self.contacts()
        )

    def center_of_mass(self) -> tuple[FloatArray, FloatArray]:
        """Whole-body COM position (m) and velocity (m/s), world, at the current state.

        Computed on a scratch copy (kinematics of the current qpos/qvel), so it does not
        disturb the stepping data; total linear momentum = ``total_mass`` × velocity.
        """
        m, s, d = self.model, self._scratch, self.data
        s.qpos[:] = d.qpos
        s.qvel[:] = d.qvel
        mujoco.mj_kinematics(m, s)
        mujoco.mj_comPos(m, s)
        mujoco.mj_comVel(m, s)
        mujoco.mj_subtreeVel(m, s)
        return s.subtree_com[self._root].copy(), s.subtree_linvel[self._root].copy()

    # ------------------------------------------------------------------ viewer
    def sync_viewer(self) -> None:
        """Redraw the viewer (if open) with the current state; ``run`` does this at 60 Hz."""
        if self._viewer is not None:
            self._viewer.sync()

    def open_viewer(self) -> bool:
        """Open the passive MuJoCo viewer if a display exists; returns whether it is open.

        Headless (no ``DISPLAY``/``WAYLAND_DISPLAY``): warns and returns False; the
        simulation is unaffected. The viewer only reads the data (physics stays lockstep).
        """
        if self._viewer is not None:
            return True
        if not _display_available():
            warnings.warn("no DISPLAY: running headless without the MuJoCo viewer", stacklevel=2)
            return False
        import mujoco.viewer

        self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
        return True

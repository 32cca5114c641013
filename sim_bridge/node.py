"""ROS 2 node `sim_bridge`: the in-process MuJoCo :class:`~sim_bridge.sim.Simulation` over DDS.

A thin adapter (STYLE.md §1): messages in → ``Simulation`` calls → messages out. Parameters
(defaults in ``config/sim_bridge.yaml``, descriptions and ranges in :data:`PARAMS`):

* ``model``, ``timestep`` (1 kHz), ``feet``, ``contact_threshold``, ``servo.*``,
  ``push_script``, ``viewer``: as for the in-process API (read-only).
* ``pacing``: ``realtime`` | ``fast`` | ``lockstep`` (may be changed at run time);
  ``real_time_factor`` (realtime speed).
* ``keyframe``: what ``/sim/reset`` returns to (checked against the model's keyframes).
* ``publish_every``: sensor topics and ``/clock`` every N physics steps (1 = every step).
* ``lockstep_steps_per_command``: in lockstep, physics steps taken per received
  ``/joint_commands`` message (0 = commands never advance time; at most
  ``max_step_request``, checked at start-up and on every change).
* ``max_step_request``: the most steps one ``/sim/step`` request may ask for (read-only;
  10 000 = 10 s of sim time at 1 kHz).
* ``sensor_qos_depth``, ``loop_period``, ``status_period`` (read-only).

Published (all stamps are simulation time, ``round(step_count · timestep · 1e9)`` ns,
:meth:`Simulation.time_ns`; ``/sim/status`` ``sim_time`` and the StepSim response's
``sim_time`` are the same ``step_count · timestep`` in s):

* ``/joint_states`` sensor_msgs/JointState: name, position (rad), velocity (rad/s), effort
  (servo torque of the last step, N·m), model joint order; ``header.frame_id`` empty.
* ``/base_odom`` nav_msgs/Odometry: ``header.frame_id`` ``world``, ``child_frame_id`` the
  root body (``pelvis``). Pose: pelvis origin and orientation in ``world``. Twist: **both
  parts in the child (pelvis) frame** (REP 105): linear = Rᵀ v_world (m/s), angular = ω_body
  (rad/s), i.e. ``BaseState.linear_velocity_body`` and ``BaseState.angular_velocity``.
* ``/foot_contacts`` balance_msgs/FootContacts: per foot name, in_contact, the total contact
  wrench on the foot in the world frame with its torque taken **about the foot's COP**
  (τ_cop = τ_sole + (r_sole − cop) × F, as FootContact.msg says), and the COP (world).
* ``/clock`` rosgraph_msgs/Clock with every sensor publication (best effort, depth 1, like
  rclcpp's ClockQoS); the node itself never uses sim time (``use_sim_time`` is forced false:
  it is the clock's source, its timers run on the steady clock).
* ``/sim/push`` geometry_msgs/WrenchStamped, two samples per push as the bag tools record
  them: at its start (stamp = start time, force F in N, world frame) and at its end (stamp
  = start + duration, zero wrench). ``header.frame_id`` names the pushed body. The torque
  is the moment of F about the body frame origin, world frame, at the start:
  τ = (R_body p_body) × F (R as MuJoCo last computed it, ≤ 1 step old), so the application point is p = x_body + R_body p_body, and its
  component normal to F is F × τ / |F|² (the full body-frame point is in the ApplyPush
  request / the push script). A push that ``/sim/reset`` cuts short ends at the reset: its
  end sample (zero wrench) is stamped at the sim time the reset left, and published before
  the reset state. Reliable, depth 10.
* ``/sim/status`` diagnostic_msgs/DiagnosticStatus every ``status_period`` wall seconds:
  ``message`` running/paused/lockstep; values ``sim_time`` (s, repr), ``step_count``,
  ``real_time_factor`` (sim s per wall s over the last period), ``mode``, ``paused``,
  ``model``, ``keyframe``, ``lag`` (realtime: backlog dropped in the period, s). Level WARN
  when realtime pacing could not keep up in the period.
* ``/diagnostics`` (DiagnosticsCounter): accepted/rejected commands and pushes by reason.

QoS: ``/joint_states``, ``/base_odom``, ``/foot_contacts`` are RELIABLE, KEEP_LAST
``sensor_qos_depth`` (50): the estimator and the recorder need every 1 kHz sample, and a
reliable writer also serves best-effort (sensor-data) readers. KEEP_LAST means a stalled
reader never blocks the simulation; it loses the oldest samples instead (so a reader that
must see every sample of a long ``/sim/step`` asks for chunks ≤ the depth, or raises it).

Subscribed: ``/joint_commands`` sensor_msgs/JointState (reliable, depth
``sensor_qos_depth``): ``name`` + ``position`` targets (rad), optional ``velocity``
(rad/s) and ``effort`` feed-forward (N·m) arrays, empty = none; empty ``name`` with one
position per joint = model order. Joints not named keep their targets. Unknown or repeated
names, wrong lengths, NaN/inf, absurd magnitudes (|position| > 1e4 rad, |velocity| > 1e3
rad/s, |effort| > 1e6 N·m: ``command_too_large``): the message is dropped (previous command
held), counted on ``/diagnostics`` by reason, and logged (throttled). An accepted command
is bounded before it reaches the servos: position targets of limited joints are clipped to
the joint range (``Simulation.set_command``, as in-process); each such message counts
``command_clamped`` (and ``ok_commands``) and is logged (throttled) with the joints and values
clipped. Efforts are not clipped on their own: the servo clamps its total output (PD plus
feed-forward) to the actuator force range, as the in-process runner's does, so a trajectory
over ROS is the in-process one (clipping a feed-forward above the range before the PD term
changed IK-controller walks, whose feed-forward exceeds the ankles' range).

Instability: if MuJoCo flags a NaN/Inf/huge value during the steps (``SimError`` from
``Simulation.step``, e.g. a very hard push on a light body), the node counts
``sim_unstable`` on ``/diagnostics``, logs it, and resets to the ``keyframe`` parameter as
``/sim/reset`` does (the end sample of an acting push is published first, stamped at the
failure's step); the remaining steps of that batch are dropped and a ``/sim/step`` request
answers success false with the reason.

Services: ``/sim/apply_push`` balance_msgs/ApplyPush (starts at the current step; rejected
with the reason when the body is unknown, the force is not finite or above 10 kN, the point
is not finite or more than 1 m from the body origin, or the duration is not in (0, 10] s or
shorter than half a timestep); ``/sim/reset`` std_srvs/Trigger (to the ``keyframe``
parameter; time 0; API pushes forgotten, those acting end on /sim/push; push script
rescheduled); ``/sim/pause`` std_srvs/SetBool; ``/sim/step`` balance_msgs/StepSim (N steps
while paused or in lockstep, 0 = publish the current state again; the response carries
step_count and sim_time; states are published as in running). A request for more than
``max_step_request`` steps is refused (success false, nothing stepped; the message gives
the maximum and the request): the steps run in the executor's only thread, so one request
for 2³² − 1 steps would hold off every other input, pause and reset included, for days.
The limit counts steps, not sim seconds, because the blocked wall time is per step.

Modes. *realtime*: a steady-clock timer every ``loop_period`` steps the simulation up to
``real_time_factor`` × elapsed wall time (a backlog over 0.1 s sim time is dropped and
reported as lag). The schedule starts at the first timer callback after start-up, a
resume, a reset or a parameter change, so start-up time is never a backlog. *fast*: each
timer callback steps for ``loop_period`` of wall time, then returns to the executor.
*lockstep*: time advances only on ``/sim/step`` or, with
``lockstep_steps_per_command`` = N > 0, by N steps after each ``/joint_commands`` message
(accepted or rejected: a controller waiting for the next state never stalls; a rejected one
leaves the previous command in force). Everything runs in the executor's one thread, in the
order messages and requests arrive, so the trajectory is exactly the in-process
``set_command``/``apply_push``/``step`` sequence: the same inputs in the same order give
bit-identical states (the tests compare the published float64s with ``==``). Clients that
need determinism across topics and services wait for each effect (the next state or the
service response) before sending the next input.

Stepping in the executor thread (no physics thread) keeps every input handled between
batches without locks. The executor is rclpy's SingleThreadedExecutor (see
:func:`make_executor`: the EventsExecutor never answered a service call here).

Cost: the four state messages are published as CDR bytes patched in place
(:class:`StateEncoder`), ≈4× cheaper than building and converting messages (asynchronous
Fast DDS writes are opt-in, see :func:`main`). Measured by ``benchmarks/bench_sim_node.py``
on the shared 2-core machine at load average 11–14 (raw ``mj_step`` 46–71 µs there vs 7 µs
unloaded): see the benchmark's output for the figures of a run; realtime pacing holds
RTF 1.00 (0.997–1.000 per 0.2 s status period).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import struct
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar, cast

from balance_estimators.errors import ConfigError, ModelError, SimError, StateError
from balance_estimators.nodes.common import (
    DiagnosticsCounter,
    ParamSpec,
    declare_parameters,
    load_defaults,
    run_node,
)

try:  # everything a set-up venv has; without it main() prints how to set up (no traceback)
    import numpy as np
    from balance_msgs.msg import FootContact, FootContacts
    from balance_msgs.srv import ApplyPush, StepSim
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from numpy.typing import NDArray
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock as ClockMsg
    from sensor_msgs.msg import JointState
    from std_srvs.srv import SetBool, Trigger

    from sim_bridge.config import parse_parameters
    from sim_bridge.contacts import Contacts
    from sim_bridge.pushes import MAX_PUSH_DURATION, MAX_PUSH_FORCE, MAX_PUSH_OFFSET
    from sim_bridge.servo import MAX_EFFORT, MAX_POSITION_TARGET, MAX_VELOCITY_TARGET
    from sim_bridge.sim import Pacing, Simulation
except ImportError:  # pragma: no cover - main() prints the set-up instructions instead
    Node = object  # type: ignore[misc,assignment]

__all__ = [
    "NODE_NAME",
    "PARAMS",
    "CdrTemplate",
    "SimBridgeNode",
    "StateEncoder",
    "main",
    "make_executor",
    "param_specs",
    "state_messages",
]

NODE_NAME = "sim_bridge"
YAML_FILE = "sim_bridge.yaml"
WORLD_FRAME = "world"
PACINGS = ("lockstep", "fast", "realtime")
"""Values of the ``pacing`` parameter (:class:`sim_bridge.sim.Pacing`)."""
MAX_BACKLOG = 0.1
"""Realtime pacing drops a backlog larger than this (s of sim time) and reports it as lag."""

PARAMS = [
    ParamSpec("model", "bundled model name (biped, humanoid) or MJCF path", read_only=True),
    ParamSpec(
        "keyframe", "keyframe /sim/reset returns to ('' = the model's qpos0); one of the model's"
    ),
    ParamSpec("timestep", "physics step, s (1 kHz = 0.001)", 1e-4, 1e-2, read_only=True),
    ParamSpec(
        "pacing",
        "realtime: RTF-paced timer; fast: as fast as possible; lockstep: steps only on "
        "/sim/step or per /joint_commands message",
        choices=PACINGS,
    ),
    ParamSpec("real_time_factor", "sim seconds per wall second under realtime pacing", 1e-3, 1e3),
    ParamSpec("viewer", "open the MuJoCo viewer (only when a display exists)", read_only=True),
    ParamSpec(
        "contact_threshold", "minimum foot normal force for in_contact, N", 0.0, 1e4, read_only=True
    ),
    ParamSpec("feet", "foot body names reported on /foot_contacts", read_only=True),
    ParamSpec(
        "push_script",
        "YAML push script ({time, body, force, point, duration} list); '' = none",
        read_only=True,
    ),
    ParamSpec("publish_every", "publish sensor topics and /clock every N physics steps", 1, 1000),
    ParamSpec(
        "lockstep_steps_per_command",
        "lockstep: physics steps per received /joint_commands message (0 = none)",
        0,
        1_000_000,
    ),
    ParamSpec(
        "max_step_request",
        "most physics steps one /sim/step request may take (larger requests are refused)",
        1,
        10_000_000,
        read_only=True,
    ),
    ParamSpec(
        "sensor_qos_depth",
        "KEEP_LAST depth of the reliable sensor topics and of /joint_commands",
        1,
        10_000,
        read_only=True,
    ),
    ParamSpec(
        "loop_period",
        "wall period of the stepping timer (realtime) / wall time per batch (fast), s",
        1e-4,
        0.1,
        read_only=True,
    ),
    ParamSpec("status_period", "wall period of /sim/status, s", 0.01, 60.0, read_only=True),
]
"""Every parameter except the generated ``servo.<model>.<group>.{kp,kd}`` gains."""


def param_specs(defaults: Mapping[str, Any]) -> list[ParamSpec]:
    """:data:`PARAMS` plus one spec per servo gain key of the YAML.

    Raises:
        ConfigError: a ``servo.`` key that is not ``servo.<model>.<group>.kp|kd``.
    """
    specs = list(PARAMS)
    for key in sorted(k for k in defaults if k.startswith("servo.")):
        parts = key.split(".")
        if len(parts) != 4 or parts[3] not in ("kp", "kd"):
            raise ConfigError(f'parameter "{key}": expected servo.<model>.<group>.kp or .kd')
        unit = "N·m/rad" if parts[3] == "kp" else "N·m·s/rad"
        what = "position" if parts[3] == "kp" else "velocity"
        specs.append(
            ParamSpec(
                key,
                f"servo {what} gain of joint group '{parts[2]}' for model '{parts[1]}', {unit}",
                0.0,
                1e6,
                read_only=True,
            )
        )
    return specs


def nest_servo(values: Mapping[str, Any]) -> dict[str, Any]:
    """Flat ROS parameters → the nested ``ros__parameters`` mapping :func:`parse_parameters` reads."""
    out: dict[str, Any] = {}
    servo: dict[str, dict[str, dict[str, float]]] = {}
    for key, value in values.items():
        if key.startswith("servo."):
            _, model, group, gain = key.split(".")
            servo.setdefault(model, {}).setdefault(group, {})[gain] = value
        else:
            out[key] = value
    out["servo"] = servo
    return out


F = TypeVar("F", bound=Callable[..., Any])


def _quiet_at_shutdown(fn: F) -> F:
    """Callback wrapper for a clean Ctrl-C: a KeyboardInterrupt raised inside the callback
    shuts the context down (the spin then ends), and an error raised because the context was
    shut down mid-callback ("publisher's context is invalid") ends the callback silently."""

    @functools.wraps(fn)
    def wrapper(self: SimBridgeNode, *args: Any) -> Any:
        try:
            return fn(self, *args)
        except KeyboardInterrupt:  # Ctrl-C landed in this callback: end the spin cleanly
            # rclpy's own signal handler may be shutting the context down at the same moment
            # ("rcl_shutdown already called": seen once in CI); either way the spin ends.
            with contextlib.suppress(Exception):
                self.context.try_shutdown()
        except Exception:
            if self.context.ok():
                raise
        return args[-1] if len(args) == 2 else None  # a service returns its response

    return cast(F, wrapper)


def _stamp(msg_stamp: Any, ns: int) -> None:
    msg_stamp.sec, msg_stamp.nanosec = divmod(ns, 1_000_000_000)


def _root_name(sim: Simulation) -> str:
    """Name of the floating-base body (the free joint's body), ``pelvis`` for the bundled models."""
    return str(sim.model.body(int(sim.model.jnt_bodyid[0])).name)


def foot_rows(con: Contacts) -> list[tuple[float, ...]]:
    """Per foot (F, τ_cop, cop): force (N), torque about the COP (N·m), COP (m), world frame.

    τ_cop = τ_sole + (r_sole − cop) × F (FootContact.msg carries the torque about the COP;
    the simulation reports it about the sole centre r_sole).
    """
    rows: list[tuple[float, ...]] = []
    for (fx, fy, fz), (t0, t1, t2), r, c in zip(
        con.forces.tolist(),
        con.torques.tolist(),
        con.references.tolist(),
        con.cops.tolist(),
        strict=True,
    ):
        rx, ry, rz = r[0] - c[0], r[1] - c[1], r[2] - c[2]
        rows.append(
            (
                fx,
                fy,
                fz,
                t0 + ry * fz - rz * fy,
                t1 + rz * fx - rx * fz,
                t2 + rx * fy - ry * fx,
                c[0],
                c[1],
                c[2],
            )
        )
    return rows


def state_messages(sim: Simulation, ns: int) -> tuple[Any, Any, Any, Any]:
    """The four state messages of the current step, built field by field.

    Returns (rosgraph_msgs/Clock, sensor_msgs/JointState, nav_msgs/Odometry,
    balance_msgs/FootContacts) stamped ``ns`` (see the module docstring for frames). This is
    the reference :class:`StateEncoder` is tested against, byte for byte.
    """
    clock = ClockMsg()
    _stamp(clock.clock, ns)
    js = sim.joint_states()
    joints = JointState(name=list(js.names))
    _stamp(joints.header.stamp, ns)
    joints.position, joints.velocity, joints.effort = (
        js.positions.tolist(),
        js.velocities.tolist(),
        js.efforts.tolist(),
    )
    base = sim.base_state()
    odom = Odometry(child_frame_id=_root_name(sim))
    odom.header.frame_id = WORLD_FRAME
    _stamp(odom.header.stamp, ns)
    pose, tw = odom.pose.pose, odom.twist.twist
    pose.position.x, pose.position.y, pose.position.z = base.position.tolist()
    o = pose.orientation
    o.x, o.y, o.z, o.w = base.orientation_xyzw.tolist()
    tw.linear.x, tw.linear.y, tw.linear.z = base.linear_velocity_body.tolist()
    tw.angular.x, tw.angular.y, tw.angular.z = base.angular_velocity.tolist()
    con = sim.contacts()
    contacts = FootContacts()
    contacts.header.frame_id = WORLD_FRAME
    _stamp(contacts.header.stamp, ns)
    for k, (name, row) in enumerate(zip(con.names, foot_rows(con), strict=True)):
        f = FootContact(name=name, in_contact=bool(con.in_contact[k]))
        w = f.wrench
        w.force.x, w.force.y, w.force.z = row[:3]
        w.torque.x, w.torque.y, w.torque.z = row[3:6]
        f.cop.x, f.cop.y, f.cop.z = row[6:]
        contacts.feet.append(f)
    return clock, joints, odom, contacts


class CdrTemplate:
    """The CDR serialization of one message with fixed-size strings and sequences, and the
    byte offsets of its scalar fields, so a publication patches bytes instead of building
    and converting a message (rclpy publishes ``bytes`` as a serialized message).

    Offsets are found by serializing the prototype with one field changed and locating the
    bytes that differ, so they follow rosidl's CDR layout (alignment included) exactly.

    Args:
        prototype: the message with every string and sequence at its final length.
    """

    def __init__(self, prototype: Any) -> None:
        self._msg = prototype
        self.buf = bytearray(serialize_message(prototype))

    def _offset(self, path: str, probe: Any, pattern: bytes) -> int:
        """Offset of field ``path`` (dotted, with ``[i]`` indices): where the bytes of
        ``probe`` (encoded as ``pattern``, unique in the message) appear when the field is
        set to it. (Padding bytes are not compared: rosidl leaves them uninitialised.)"""
        *parents, last = path.split(".")
        obj = self._msg
        for part in parents:
            obj = _item(obj, part)
        name, idx = _split_index(last)
        container = getattr(obj, name)
        old = container[idx] if idx is not None else container
        if idx is not None:
            container[idx] = probe
        else:
            setattr(obj, name, probe)
        changed = serialize_message(self._msg)
        if idx is not None:
            container[idx] = old
        else:
            setattr(obj, name, old)
        at = changed.find(pattern)
        if at < 0 or changed.find(pattern, at + 1) >= 0 or len(changed) != len(self.buf):
            raise RuntimeError(f"CdrTemplate: cannot locate field {path}")
        return at

    def doubles(self, first: str, count: int) -> NDArray[np.float64]:
        """A writable float64 view of ``count`` consecutive doubles from field ``first``."""
        off = self._offset(first, _PROBE_DOUBLE, struct.pack("<d", _PROBE_DOUBLE))
        return np.ndarray((count,), dtype="<f8", buffer=self.buf, offset=off)

    def stamp(self, path: str) -> int:
        """Byte offset of a builtin_interfaces/Time (int32 sec, uint32 nanosec)."""
        return self._offset(path + ".sec", _PROBE_INT, struct.pack("<i", _PROBE_INT))

    def after_string(self, text: str) -> int:
        """Offset of the byte after the (unique) CDR string ``text``: where a bool (alignment
        1) that follows a string field lives, e.g. FootContact.in_contact after its name."""
        pattern = struct.pack("<I", len(text) + 1) + text.encode() + b"\x00"
        at = self.buf.find(pattern)
        if at < 0 or self.buf.find(pattern, at + 1) >= 0:
            raise RuntimeError(f"CdrTemplate: string {text!r} is not unique in the message")
        return at + len(pattern)


_PROBE_INT = 0x5A5B5C5D
_PROBE_DOUBLE = -1.2345678912345678e-300  # no zero byte in its IEEE-754 encoding


def _split_index(part: str) -> tuple[str, int | None]:
    if part.endswith("]"):
        name, idx = part[:-1].split("[")
        return name, int(idx)
    return part, None


def _item(obj: Any, part: str) -> Any:
    name, idx = _split_index(part)
    value = getattr(obj, name)
    return value if idx is None else value[idx]


_TIME = struct.Struct("<iI")


class StateEncoder:
    """Serialized /clock, /joint_states, /base_odom, /foot_contacts of a simulation's current
    step, written into :class:`CdrTemplate` buffers (≈4× cheaper to publish than messages).

    ``encode(ns)`` returns bytes that deserialize to exactly :func:`state_messages` (checked
    once at construction and in the tests).
    """

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim
        clock, joints, odom, contacts = state_messages(sim, 0)
        self._clock = CdrTemplate(clock)
        self._t_clock = self._clock.stamp("clock")
        self._joints = CdrTemplate(joints)
        n = len(sim.joint_names)
        self._t_joints = self._joints.stamp("header.stamp")
        self._q = self._joints.doubles("position[0]", n)
        self._v = self._joints.doubles("velocity[0]", n)
        self._e = self._joints.doubles("effort[0]", n)
        self._odom = CdrTemplate(odom)
        self._t_odom = self._odom.stamp("header.stamp")
        self._pose = self._odom.doubles("pose.pose.position.x", 7)
        self._twist = self._odom.doubles("twist.twist.linear.x", 6)
        self._contacts = CdrTemplate(contacts)
        self._t_contacts = self._contacts.stamp("header.stamp")
        nf = len(contacts.feet)
        self._flags = [self._contacts.after_string(f.name) for f in contacts.feet]
        self._feet = [self._contacts.doubles(f"feet[{k}].wrench.force.x", 9) for k in range(nf)]
        ns = sim.time_ns()
        expected = state_messages(sim, ns)
        got = [
            deserialize_message(b, type(m)) for b, m in zip(self.encode(ns), expected, strict=True)
        ]
        if got != list(expected):
            raise RuntimeError("StateEncoder: byte layout differs from rosidl's serialization")

    def encode(self, ns: int) -> tuple[bytes, bytes, bytes, bytes]:
        """(clock, joint_states, base_odom, foot_contacts) CDR bytes stamped ``ns``."""
        sec, nsec = divmod(ns, 1_000_000_000)
        sim = self._sim
        _TIME.pack_into(self._clock.buf, self._t_clock, sec, nsec)
        js = sim.joint_states()
        jb = self._joints.buf
        _TIME.pack_into(jb, self._t_joints, sec, nsec)
        self._q[:] = js.positions
        self._v[:] = js.velocities
        self._e[:] = js.efforts
        base = sim.base_state()
        ob = self._odom.buf
        _TIME.pack_into(ob, self._t_odom, sec, nsec)
        pose = self._pose
        pose[:3] = base.position
        pose[3:6] = base.orientation[1:]
        pose[6] = base.orientation[0]
        tw = self._twist
        tw[:3] = base.linear_velocity_body
        tw[3:] = base.angular_velocity
        con = sim.contacts()
        cb = self._contacts.buf
        _TIME.pack_into(cb, self._t_contacts, sec, nsec)
        for k, (view, row) in enumerate(zip(self._feet, foot_rows(con), strict=True)):
            cb[self._flags[k]] = con.in_contact[k]
            view[:] = row
        return bytes(self._clock.buf), bytes(jb), bytes(ob), bytes(cb)


class SimBridgeNode(Node):
    """The ``sim_bridge`` node (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME, parameter_overrides=[Parameter("use_sim_time", value=False)])
        defaults = load_defaults(NODE_NAME, YAML_FILE)
        self._values = declare_parameters(self, param_specs(defaults), defaults)
        v = self._values
        cfg = parse_parameters(nest_servo(v))
        try:
            self.sim = Simulation(cfg.model, config=cfg, viewer=False)
        except (ModelError, SimError) as exc:
            raise ConfigError(str(exc)) from None
        if v["keyframe"] and v["keyframe"] not in self.sim.keyframes:
            raise ConfigError(
                f'keyframe "{v["keyframe"]}" is not in {self.sim.path.name}; '
                f"keyframes: {list(self.sim.keyframes)}"
            )
        self._mode = Pacing(v["pacing"])
        self._rtf = float(v["real_time_factor"])
        self._every = int(v["publish_every"])
        self._per_command = int(v["lockstep_steps_per_command"])
        self._max_step = int(v["max_step_request"])
        if self._per_command > self._max_step:
            raise ConfigError(self._per_command_problem(self._per_command))
        self._period = float(v["loop_period"])
        self._paused = False
        self._steps_total = 0  # steps since start (not reset), for the measured RTF
        self._lag = 0.0
        self._failure = ""  # the last instability (see _recover)
        self._rt_t0, self._rt_step0 = 0.0, 0  # the realtime schedule: wall s, step
        self._rebase()  # takes effect at the first tick (start-up is no backlog)
        self._diag = DiagnosticsCounter(self, "inputs")
        self._push_events: list[tuple[int, bool, int]] = []  # (step, is_end, push index)
        self._published: set[tuple[int, bool]] = set()  # (push index, is_end) done
        self._encoder = StateEncoder(self.sim)
        self._make_interfaces(int(v["sensor_qos_depth"]))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(self._period, self._tick, clock=self._steady)
        self._update_timer()
        self._status_t = (time.perf_counter(), 0)
        self._status_timer = self.create_timer(
            float(v["status_period"]), self._publish_status, clock=self._steady
        )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._viewer_t = 0.0
        self._viewer = False
        if v["viewer"]:
            if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
                self._viewer = self.sim.open_viewer()
            else:
                self.get_logger().warning("viewer: true but no DISPLAY: running headless")
        self._refresh_push_events()
        self._publish_state()
        self.get_logger().info(
            f"{NODE_NAME} up: {self.sim.name} ({len(self.sim.joint_names)} joints), "
            f"{1.0 / self.sim.timestep:g} Hz physics, pacing {self._mode.value}, "
            f"publish every {self._every} step(s), keyframe {v['keyframe']!r}"
        )

    # ------------------------------------------------------------------ set-up
    def _make_interfaces(self, depth: int) -> None:
        reliable = QoSProfile(
            depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE
        )
        clock_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self._pub_joints = self.create_publisher(JointState, "/joint_states", reliable)
        self._pub_odom = self.create_publisher(Odometry, "/base_odom", reliable)
        self._pub_contacts = self.create_publisher(FootContacts, "/foot_contacts", reliable)
        self._pub_clock = self.create_publisher(ClockMsg, "/clock", clock_qos)
        self._pub_push = self.create_publisher(WrenchStamped, "/sim/push", 10)
        self._pub_status = self.create_publisher(DiagnosticStatus, "/sim/status", 10)
        self.create_subscription(JointState, "/joint_commands", self._on_command, reliable)
        self.create_service(ApplyPush, "/sim/apply_push", self._on_apply_push)
        self.create_service(Trigger, "/sim/reset", self._on_reset)
        self.create_service(SetBool, "/sim/pause", self._on_pause)
        self.create_service(StepSim, "/sim/step", self._on_step)

    # ------------------------------------------------------------------ stepping
    def _rebase(self) -> None:
        """Restart the realtime schedule from the next tick and the step count then (no
        catch-up burst for the time until that tick, e.g. the rest of start-up)."""
        self._rt_rebase = True

    def _per_command_problem(self, n: int) -> str:
        return (
            f"lockstep_steps_per_command must be <= max_step_request ({self._max_step}: the "
            f"most steps one input may take in the executor's only thread); got {n}"
        )

    def _update_timer(self) -> None:
        """Run the stepping timer only when time advances on its own (not paused, not
        lockstep), so an idle node does not wake every loop period."""
        if self._paused or self._mode is Pacing.LOCKSTEP:
            self._timer.cancel()
        elif self._timer.is_canceled():
            self._timer.reset()

    @_quiet_at_shutdown
    def _tick(self) -> None:
        """Stepping timer: realtime → the steps due by now; fast → steps for one loop period."""
        if self._paused or self._mode is Pacing.LOCKSTEP:
            return
        if self._mode is Pacing.REALTIME:
            now = time.perf_counter()
            if self._rt_rebase:
                self._rt_rebase = False
                self._rt_t0, self._rt_step0 = now, self.sim.step_count
            due = self._rt_step0 + int((now - self._rt_t0) * self._rtf / self.sim.timestep)
            n = due - self.sim.step_count
            cap = max(1, round(MAX_BACKLOG / self.sim.timestep))
            if n > cap:
                self._lag = max(self._lag, (n - cap) * self.sim.timestep / self._rtf)
                self._rt_step0 -= n - cap  # drop the backlog: the schedule restarts later
                n = cap
            if n > 0:
                self._advance(n)
        else:
            deadline = time.perf_counter() + self._period
            chunk = self._every
            ok = self.context.ok
            while time.perf_counter() < deadline and ok():
                self._advance(chunk)
        self._sync_viewer()

    def _advance(self, n: int) -> bool:
        """Take ``n`` physics steps, publishing the state every ``publish_every`` steps and
        the push samples at their steps. False when MuJoCo went unstable (the simulation is
        then back at the keyframe and the remaining steps are dropped)."""
        sim = self.sim
        every = self._every
        events = self._push_events
        left = n
        while left > 0:
            k = sim.step_count
            m = min(left, every - k % every)
            if events and events[0][0] - k < m:
                m = max(1, events[0][0] - k)
            try:
                sim.step(m)
            except SimError as exc:
                self._recover(exc)
                return False
            left -= m
            self._steps_total += m
            k += m
            if k % every == 0:
                self._publish_state()
            if events and events[0][0] <= k:
                self._publish_push_events()
        return True

    def _recover(self, exc: SimError) -> None:
        """After an instability: count and log it, end the acting pushes on /sim/push at the
        failure's step, reset to the keyframe parameter and publish the reset state."""
        key = self._values["keyframe"]
        self._failure = self.sim.failure or str(exc)
        self._diag.count(
            "sim_unstable", f"{self._failure}; reset the simulation to keyframe {key!r}"
        )
        self._restart(key)

    def _restart(self, key: str) -> None:
        """Reset to ``key`` as /sim/reset does: the end sample of each acting push first
        (stamped before time returns to 0), then the reset, the push script's samples and
        the step-0 state."""
        self._end_pushes_now()
        self.sim.reset(key)
        self._rebase()
        self._published.clear()
        self._refresh_push_events()
        self._publish_state()

    def _sync_viewer(self) -> None:
        if self._viewer:
            now = time.perf_counter()
            if now >= self._viewer_t:
                self.sim.sync_viewer()
                self._viewer_t = now + 1.0 / 60.0

    # ------------------------------------------------------------------ publishing
    def _publish_state(self) -> None:
        """Publish /clock, /joint_states, /base_odom and /foot_contacts of the current step."""
        clock, joints, odom, contacts = self._encoder.encode(self.sim.time_ns())
        self._pub_clock.publish(clock)
        self._pub_joints.publish(joints)
        self._pub_odom.publish(odom)
        self._pub_contacts.publish(contacts)

    def _refresh_push_events(self) -> None:
        """Rebuild the queue of /sim/push samples still to publish from the simulation's pushes."""
        k = self.sim.step_count
        ev: list[tuple[int, bool, int]] = []
        for i, r in enumerate(self.sim.pushes):
            for step, is_end in ((r.start_step, False), (r.start_step + r.num_steps, True)):
                if step >= k and (i, is_end) not in self._published:
                    ev.append((step, is_end, i))
        ev.sort()
        self._push_events = ev
        self._publish_push_events()

    def _publish_push_events(self) -> None:
        """Publish the queued /sim/push samples due by the current step."""
        k = self.sim.step_count
        ev = self._push_events
        while ev and ev[0][0] <= k:
            step, is_end, i = ev.pop(0)
            self._publish_push_sample(i, is_end, step)

    def _publish_push_sample(self, i: int, is_end: bool, step: int) -> None:
        """Publish the start (wrench) or end (zero) /sim/push sample of push ``i``, stamped
        ``step · timestep``, and remember it as published."""
        self._published.add((i, is_end))
        rec = self.sim.pushes[i]
        msg = WrenchStamped()
        _stamp(msg.header.stamp, self.sim.time_ns(step))
        msg.header.frame_id = rec.body
        if not is_end:
            b = self.sim.model.body(rec.body).id
            R = self.sim.data.xmat[b].reshape(3, 3)
            F = np.asarray(rec.force)
            tau = np.cross(R @ np.asarray(rec.point), F)
            w = msg.wrench
            w.force.x, w.force.y, w.force.z = (float(c) for c in F)
            w.torque.x, w.torque.y, w.torque.z = (float(c) for c in tau)
        self._pub_push.publish(msg)

    def _end_pushes_now(self) -> None:
        """Publish the end sample of every push whose start sample is out and whose end is
        not (those acting now), stamped at the current step: a reset cuts them short here,
        and /sim/push promises two samples per push."""
        k = self.sim.step_count
        for i in range(len(self.sim.pushes)):
            if (i, False) in self._published and (i, True) not in self._published:
                self._publish_push_sample(i, True, k)

    @_quiet_at_shutdown
    def _publish_status(self) -> None:
        now = time.perf_counter()
        t0, s0 = self._status_t
        self._status_t = (now, self._steps_total)
        rtf = (self._steps_total - s0) * self.sim.timestep / (now - t0) if now > t0 else 0.0
        st = DiagnosticStatus(name=f"{NODE_NAME}: simulation", hardware_id=self.sim.name)
        lagging = self._mode is Pacing.REALTIME and not self._paused and self._lag > 0.0
        st.level = DiagnosticStatus.WARN if lagging else DiagnosticStatus.OK
        st.message = "paused" if self._paused else self._mode.value
        values = {
            "sim_time": repr(self.sim.time),
            "step_count": str(self.sim.step_count),
            "real_time_factor": f"{rtf:.6g}",
            "mode": self._mode.value,
            "paused": str(self._paused).lower(),
            "model": self.sim.name,
            "keyframe": self._values["keyframe"],
            "lag": f"{self._lag:.6g}",
        }
        self._lag = 0.0  # lag is reported per status period
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        self._pub_status.publish(st)

    # ------------------------------------------------------------------ inputs
    def _command_problem(self, msg: JointState) -> tuple[str, str] | None:
        """(reason, message) when a /joint_commands message cannot be applied, else None."""
        names, n = list(msg.name), len(msg.position)
        known = self.sim.joint_names
        if not names:
            if n != len(known):
                return "command_length", (
                    f"/joint_commands without names needs {len(known)} positions (model order); "
                    f"got {n}"
                )
        else:
            unknown = [x for x in names if x not in known]
            if unknown:
                return "command_unknown_joint", (
                    f"/joint_commands names joints not in the model: {unknown}; known: {list(known)}"
                )
            if len(set(names)) != len(names):
                return "command_repeated_joint", f"/joint_commands repeats joint names: {names}"
            if n != len(names):
                return "command_length", (
                    f"/joint_commands has {len(names)} names but {n} positions"
                )
        for field in ("velocity", "effort"):
            m = len(getattr(msg, field))
            if m not in (0, n):
                return "command_length", (
                    f"/joint_commands {field} has {m} entries; expected 0 or {n}"
                )
        for field in ("position", "velocity", "effort"):
            a = np.asarray(getattr(msg, field), dtype=np.float64)
            if not np.all(np.isfinite(a)):
                return "command_nonfinite", f"/joint_commands {field} has NaN or inf entries"
        for field, limit, unit in (
            ("position", MAX_POSITION_TARGET, "rad"),
            ("velocity", MAX_VELOCITY_TARGET, "rad/s"),
            ("effort", MAX_EFFORT, "N·m"),
        ):
            a = np.asarray(getattr(msg, field), dtype=np.float64)
            if a.size and float(np.max(np.abs(a))) > limit:
                return "command_too_large", (
                    f"/joint_commands {field} must be within ±{limit:g} {unit}; "
                    f"got {float(a[np.argmax(np.abs(a))]):g}"
                )
        return None

    @_quiet_at_shutdown
    def _on_command(self, msg: JointState) -> None:
        problem = self._command_problem(msg)
        if problem is None:
            try:
                # efforts unclipped, as in-process: the servo clamps its total output (PD +
                # feed-forward) to the force range, so the node's trajectory is the runner's
                clipped = self.sim.set_command(
                    msg.position, list(msg.name) or None, msg.velocity, msg.effort
                )
                self._diag.count("ok_commands")
                if clipped:
                    self._diag.count(
                        "command_clamped", f"/joint_commands clipped: {'; '.join(clipped)}"
                    )
            except StateError as exc:
                problem = ("command_invalid", f"/joint_commands rejected: {exc}")
        if problem is not None:
            self._diag.count(problem[0], problem[1] + "; previous command held")
        if self._mode is Pacing.LOCKSTEP and self._per_command > 0 and not self._paused:
            self._advance(self._per_command)

    def _push_reason(self, req: ApplyPush.Request) -> str:
        if req.body not in self.sim.body_names:
            return "push_unknown_body"
        f = np.array([req.force.x, req.force.y, req.force.z])
        if not np.all(np.isfinite(f)) or np.linalg.norm(f) > MAX_PUSH_FORCE:
            return "push_bad_force"
        p = np.array([req.point.x, req.point.y, req.point.z])
        if not np.all(np.isfinite(p)) or np.linalg.norm(p) > MAX_PUSH_OFFSET:
            return "push_bad_point"
        if not (math.isfinite(req.duration) and 0.0 < req.duration <= MAX_PUSH_DURATION):
            return "push_bad_duration"
        if round(req.duration / self.sim.timestep) < 1:  # shorter than half a timestep
            return "push_bad_duration"
        return "push_invalid"

    @_quiet_at_shutdown
    def _on_apply_push(self, req: ApplyPush.Request, res: ApplyPush.Response) -> ApplyPush.Response:
        force = (req.force.x, req.force.y, req.force.z)
        point = (req.point.x, req.point.y, req.point.z)
        try:
            rec = self.sim.apply_push(req.body, force, point, req.duration)
        except SimError as exc:
            res.accepted, res.message, res.impulse = False, str(exc), 0.0
            self._diag.count(self._push_reason(req), f"/sim/apply_push rejected: {exc}")
            return res
        self._diag.count("ok_pushes")
        res.accepted = True
        res.impulse = float(np.linalg.norm(rec.impulse))
        res.message = (
            f"push on {rec.body} from t = {rec.start_time:.6f} s for {rec.duration:g} s "
            f"({rec.num_steps} steps), impulse {res.impulse:.6g} N·s"
        )
        self._refresh_push_events()
        return res

    @_quiet_at_shutdown
    def _on_reset(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        key = self._values["keyframe"]
        self._restart(key)  # the keyframe parameter is validated, so reset cannot fail
        res.success = True
        res.message = f"reset to keyframe {key!r}: time 0, step 0"
        return res

    @_quiet_at_shutdown
    def _on_pause(self, req: SetBool.Request, res: SetBool.Response) -> SetBool.Response:
        was = self._paused
        self._paused = bool(req.data)
        self._update_timer()
        if was and not self._paused:
            self._rebase()
        res.success = True
        state = "paused" if self._paused else "running"
        res.message = f"{state} at t = {self.sim.time:.6f} s (step {self.sim.step_count})"
        return res

    @_quiet_at_shutdown
    def _on_step(self, req: StepSim.Request, res: StepSim.Response) -> StepSim.Response:
        if not (self._paused or self._mode is Pacing.LOCKSTEP):
            res.success = False
            res.message = "the simulation is running; pause it (/sim/pause) or use lockstep pacing"
        elif req.steps > self._max_step:
            res.success = False
            res.message = (
                f"/sim/step takes at most {self._max_step} steps per request "
                f"({self._max_step * self.sim.timestep:g} s of sim time, parameter "
                f"max_step_request); asked for {req.steps}: send several requests"
            )
        elif req.steps == 0:
            self._publish_state()
            res.success, res.message = True, "published the current state again"
        else:
            k0 = self.sim.step_count
            if self._advance(int(req.steps)):
                res.success, res.message = True, f"stepped {req.steps}"
            else:
                res.success = False
                res.message = (
                    f"stepping {req.steps} from step {k0}: {self._failure}; reset to keyframe "
                    f"{self._values['keyframe']!r} (counted as sim_unstable on /diagnostics)"
                )
            self._sync_viewer()
        res.step_count = self.sim.step_count
        res.sim_time = self.sim.time
        return res

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Cross-checks of run-time parameter changes; applies them when all pass."""
        new = {p.name: p.value for p in params}
        if "pacing" in new and new["pacing"] not in PACINGS:
            return SetParametersResult(
                successful=False, reason=f"pacing must be one of {list(PACINGS)}"
            )
        per = new.get("lockstep_steps_per_command")
        if per is not None and int(per) > self._max_step:
            return SetParametersResult(successful=False, reason=self._per_command_problem(int(per)))
        key = new.get("keyframe")
        if key and key not in self.sim.keyframes:
            return SetParametersResult(
                successful=False,
                reason=f'keyframe "{key}" is not in {self.sim.path.name}; '
                f"keyframes: {list(self.sim.keyframes)}",
            )
        self._values.update(new)
        if "pacing" in new:
            self._mode = Pacing(new["pacing"])
            self._update_timer()
        if "real_time_factor" in new:
            self._rtf = float(new["real_time_factor"])
        if "publish_every" in new:
            self._every = int(new["publish_every"])
        if "lockstep_steps_per_command" in new:
            self._per_command = int(new["lockstep_steps_per_command"])
        self._rebase()
        return SetParametersResult(successful=True)

    def destroy_node(self) -> None:
        """Close the viewer, then destroy the node."""
        self.sim.close()
        super().destroy_node()


def make_executor() -> Any:
    """rclpy's SingleThreadedExecutor; the EventsExecutor with ``BALANCE_EXECUTOR=events``.

    Measured here (rclpy 7.1 from PyPI, 2026-12-13): under the EventsExecutor a node never
    answers a service call and ignores SIGINT, even a node with nothing but one Trigger
    service; so the events executor is opt-in, as in :func:`run_node`'s default.
    """
    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get("BALANCE_EXECUTOR", "single") == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


def main(args: Sequence[str] | None = None) -> int:
    """Console-script entry point (``ros2 run balance_estimation sim_bridge``).

    Fast DDS publishes synchronously (its default). ``RMW_FASTRTPS_PUBLICATION_MODE=
    ASYNCHRONOUS`` in the environment moves the writes to Fast DDS's own thread (no GIL):
    fast pacing with a reliable reader measured 1.4× → 4.5× real time in one run and 3.2× vs
    3.1× in another (load 13–14 on 2 cores: noisy), but a burst longer than
    ``sensor_qos_depth`` then loses samples before they are sent (``/sim/step 300`` lost
    ≈ 15 % of /foot_contacts at depth 50), so it is opt-in, for runs that do not need every
    sample.
    """
    return run_node(NODE_NAME, SimBridgeNode, args, executor=make_executor)


if __name__ == "__main__":
    sys.exit(main())

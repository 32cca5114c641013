"""What every balance_estimation node shares: set-up check, parameters, diagnostics, main loop.

Nodes are thin adapters (STYLE.md §1): they declare their parameters here, convert messages
to library inputs and back, and spin. Parameter *defaults* live in ``config/<node>.yaml``
(ROS 2 parameter-file format); *descriptions and ranges* live next to the code that reads them,
in a list of :class:`ParamSpec`. A key in one place but not the other is an error at start-up.
"""

from __future__ import annotations

import contextlib
import re
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from balance_estimators._setup import SETUP_HINT
from balance_estimators.errors import BalanceError, ConfigError

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = [
    "DiagnosticsCounter",
    "EventsSpinner",
    "ParamSpec",
    "config_path",
    "declare_parameters",
    "load_defaults",
    "log_up_when_spinning",
    "make_events_executor",
    "require_ros",
    "run_node",
    "subscribe_robot_state",
]

PACKAGE = "balance_estimation"
SIGINT_SETTLE = 0.1
"""[s] `run_node` waits this long after Ctrl-C before tearing the executor down."""


def require_ros(exe: str = "<node>") -> None:
    """Exit with set-up instructions (not a stack trace) when rclpy or balance_msgs is missing."""
    try:
        import balance_msgs.msg  # noqa: F401
        import rclpy  # noqa: F401
    except ImportError as exc:
        print(SETUP_HINT.format(python=sys.executable, error=exc, exe=exe), file=sys.stderr)
        raise SystemExit(2) from None


@dataclass(frozen=True)
class ParamSpec:
    """A ROS parameter's description, optional numeric range and read-only flag.

    The default value comes from ``config/<node>.yaml``; its type fixes the parameter type.
    """

    name: str
    description: str
    min: float | None = None
    max: float | None = None
    read_only: bool = False
    choices: tuple[str, ...] = ()


def config_path(filename: str) -> Path:
    """Locate ``config/<filename>``: installed share directory first, then the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory(PACKAGE)) / "config" / filename
        if installed.is_file():
            return installed
    except Exception:  # not installed in an ament prefix: fall back to the source tree
        pass
    source = Path(__file__).resolve().parents[2] / "config" / filename
    if source.is_file():
        return source
    raise ConfigError(
        f'parameter file "{filename}" not found in the package share or {source.parent}'
    )


def load_defaults(node_name: str, filename: str) -> dict[str, Any]:
    """Read ``<node_name>: ros__parameters: {...}`` from a parameter file, flattening nested keys."""
    import yaml

    path = config_path(filename)
    data = yaml.safe_load(path.read_text()) or {}
    try:
        params = data[node_name]["ros__parameters"]
    except (KeyError, TypeError):
        raise ConfigError(f'{path}: expected top-level "{node_name}: ros__parameters:"') from None
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}{k}.", v)
        else:
            flat[prefix[:-1]] = value

    walk("", params)
    return flat


def declare_parameters(
    node: Node, specs: Sequence[ParamSpec], defaults: dict[str, Any], allow_extra: bool = False
) -> dict[str, Any]:
    """Declare every parameter with its descriptor and YAML default; return the current values.

    ``allow_extra`` (skeleton nodes only) declares YAML keys without a spec as
    "not used yet" instead of failing.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    names = {s.name for s in specs}
    missing = sorted(names - defaults.keys())
    extra = sorted(defaults.keys() - names - {"use_sim_time"})
    if missing:
        raise ConfigError(f"{node.get_name()}: no YAML default for parameters {missing}")
    if extra and not allow_extra:
        raise ConfigError(f"{node.get_name()}: YAML has parameters the node does not know: {extra}")
    values: dict[str, Any] = {}
    for spec in specs:
        default = defaults[spec.name]
        desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
        if spec.choices:
            desc.additional_constraints = "one of: " + ", ".join(spec.choices)
        if spec.min is not None and spec.max is not None:
            if isinstance(default, bool) or not isinstance(default, int | float):
                raise ConfigError(f'parameter "{spec.name}" has a range but a non-numeric default')
            if isinstance(default, int):
                desc.integer_range = [
                    IntegerRange(from_value=int(spec.min), to_value=int(spec.max), step=1)
                ]
            else:
                desc.floating_point_range = [
                    FloatingPointRange(
                        from_value=float(spec.min), to_value=float(spec.max), step=0.0
                    )
                ]
        value = _declare(node, spec, default, desc)
        if spec.choices and value not in spec.choices:
            raise ConfigError(
                f'parameter "{spec.name}" is {value!r}; expected one of: '
                + ", ".join(repr(c) for c in spec.choices)
            )
        values[spec.name] = value
    for name in extra if allow_extra else []:
        desc = ParameterDescriptor(description="(declared in the YAML; not used by this node yet)")
        values[name] = node.declare_parameter(name, defaults[name], desc).value
    return values


_TYPE_NAMES = {
    "BOOL": "a bool (true or false)",
    "INTEGER": "an integer",
    "DOUBLE": "a double",
    "STRING": "a string",
    "BYTE_ARRAY": "a list of bytes",
    "BOOL_ARRAY": "a list of bools",
    "INTEGER_ARRAY": "a list of integers",
    "DOUBLE_ARRAY": "a list of doubles",
    "STRING_ARRAY": "a list of strings",
}
_REJECTED_TYPE = re.compile(r"to '(?P<value>.*)' of type '(?P<type>\w+)'")
_REJECTED_VALUE = re.compile(r"Invalid parameter value \((?P<value>.*)\) for parameter")


def _declare(node: Node, spec: ParamSpec, default: Any, descriptor: Any) -> Any:
    """``node.declare_parameter`` with rclpy's refusal of an override (``--ros-args -p``, a
    parameter file) as a ConfigError that says what was expected."""
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.parameter import Parameter

    try:
        return node.declare_parameter(spec.name, default, descriptor).value
    except InvalidParameterTypeException as exc:
        kind = Parameter.Type.from_parameter_value(default).name
        expected = _TYPE_NAMES.get(kind, kind.lower())
        m = _REJECTED_TYPE.search(str(exc))
        got = (
            f"{_TYPE_NAMES.get(m['type'], m['type'].lower())} {m['value']}" if m else "another type"
        )
        hint = ""
        if kind == "DOUBLE" and m and m["type"] == "INTEGER":
            hint = f" (write {m['value']}.0)"
        raise ConfigError(
            f'parameter "{spec.name}" must be {expected} like its default {default!r}; '
            f"got {got}{hint}"
        ) from None
    except InvalidParameterValueException as exc:
        m = _REJECTED_VALUE.search(str(exc))
        got = m["value"] if m else "a value outside it"
        raise ConfigError(
            f'parameter "{spec.name}" must be within [{spec.min:g}, {spec.max:g}]; got {got}'
            if spec.min is not None and spec.max is not None
            else f'parameter "{spec.name}": {exc}'
        ) from None


class DiagnosticsCounter:
    """Counts dropped/invalid inputs by reason and publishes them on /diagnostics at a fixed
    rate of wall time (a steady clock: under ``use_sim_time`` the counters still go out while
    the simulation is paused or stalled, when they matter most)."""

    LOG_EVERY = 5.0
    """Seconds of wall time between two warnings of the same reason."""

    def __init__(self, node: Node, name: str, period: float = 1.0) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType

        self._node = node
        self._name = name
        self.counts: Counter[str] = Counter()
        self.values: dict[str, str] = {}
        self._logged: dict[str, float] = {}  # reason -> monotonic time of its last warning
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(period, self.publish, clock=steady)

    def count(self, reason: str, message: str | None = None) -> None:
        """Count one event; log it throttled: at most once per ``LOG_EVERY`` s per reason
        (rclpy's own throttle is per call site, so one reason silenced all the others)."""
        self.counts[reason] += 1
        if message:
            now = time.monotonic()
            last = self._logged.get(reason)
            if last is None or now - last >= self.LOG_EVERY:
                self._logged[reason] = now
                self._node.get_logger().warning(f"{message} (seen {self.counts[reason]} times)")

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        status = DiagnosticStatus(name=f"{self._node.get_name()}: {self._name}")
        status.hardware_id = self._node.get_name()
        bad = sum(v for k, v in self.counts.items() if not k.startswith("ok"))
        status.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        status.message = f"{bad} inputs dropped or invalid" if bad else "ok"
        status.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(self.counts.items())]
        status.values += [KeyValue(key=k, value=v) for k, v in sorted(self.values.items())]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def log_up_when_spinning(node: Node, line: str, then: Callable[[], None] | None = None) -> None:
    """Log the node's " up" line (and run ``then``) from the executor's first spin.

    A Ctrl-C on seeing " up" then meets an executor that already holds the node, never one
    still registering its callbacks (that aborted processes: "Destroying callback manager
    with callbacks remaining", or an executor ``__del__`` traceback). The one-shot timer runs on
    the steady clock, so it fires before any ``/clock`` arrives under sim time.
    """
    from rclpy.clock import Clock, ClockType

    timer: Any = None

    def fire() -> None:
        timer.cancel()
        node.get_logger().info(line)
        if then is not None:
            then()

    timer = node.create_timer(0.0, fire, clock=Clock(clock_type=ClockType.STEADY_TIME))


def future_stamp_text(what: str, stamp: int, sync: Any) -> str:
    """The warning for pending triggers `sync` (a StampSync) dropped as clock glitches, far
    ahead of the `what` stamped `stamp` [ns] that came after them ("future_displaced")."""
    return (
        f"earlier {what}s stamped more than {sync.max_lead * 1e-9:g} s ahead of this one "
        f"({stamp * 1e-9:.3f} s) and of the other inputs: dropped (a clock glitch?)"
    )


def subscribe_robot_state(
    node: Node,
    sync: Any,
    qos: Any,
    then: Callable[[], None],
    on_joint_stamp: Callable[[int], None] | None = None,
) -> None:
    """Subscribe ``/joint_states``, ``/base_odom`` and ``/foot_contacts`` into a
    `~balance_estimators.nodes.sync.StampSync` (keys "joints", "odom", "contacts") and call
    ``then`` (the node's drain) after each message; ``on_joint_stamp`` sees each joint-state
    stamp [ns] first. The robot-state inputs of gait_node and tracking_node."""
    from balance_msgs.msg import FootContacts
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from balance_estimators.nodes.sync import stamp_ns

    def into(key: str) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            stamp = stamp_ns(msg.header.stamp)
            if key == "joints" and on_joint_stamp is not None:
                on_joint_stamp(stamp)
            sync.add(key, stamp, msg)
            then()

        return callback

    node.create_subscription(JointState, "/joint_states", into("joints"), qos)
    node.create_subscription(Odometry, "/base_odom", into("odom"), qos)
    node.create_subscription(FootContacts, "/foot_contacts", into("contacts"), qos)


def run_node(
    exe: str,
    make_node: Callable[[], Node],
    args: Sequence[str] | None = None,
    executor: Callable[[], Any] | None = None,
) -> int:
    """Standard main: init, build the node, spin with the events executor, shut down cleanly.

    ``executor`` (optional) builds the rclpy executor to spin instead, e.g.
    ``lambda: MultiThreadedExecutor(num_threads=4)`` for a node whose action runs long
    callbacks; it is called after ``rclpy.init``. Ctrl-C (SIGINT) and external shutdown end
    the spin without a stack trace and return 0, also when the KeyboardInterrupt lands in a
    finalizer (see `_quiet_interrupts`). A configuration error (a BalanceError raised while
    the node is built, e.g. a bad robot_model, or a start-up parameter rclpy refuses) is
    printed as one line, without a traceback, and returns 2, as is a ConfigError raised while
    it spins (the recorder finds an unwritable output directory when it opens its bag); any
    other error raised while it spins (a StateError, a SimError, ...) is a bug and keeps its
    traceback.
    """
    require_ros(exe)
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=list(args) if args is not None else sys.argv)
    node = None
    spinner = None
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _quiet_interrupts(previous_hook)
    try:
        # The executor first: a node logs "up" when built, and Ctrl-C right after that must
        # not meet an executor under construction (its __del__ then prints a traceback).
        spinner = executor() if executor is not None else _make_executor()
        try:
            node = make_node()
        except BalanceError as exc:  # ConfigError, ModelError (robot_model, feet, root_body)
            print(f"{exe}: configuration error: {_one_line(exc)}", file=sys.stderr)
            return 2
        except ParameterException as exc:  # one rclpy refuses that declare_parameters did not word
            print(f"{exe}: parameter error: {_one_line(exc)}", file=sys.stderr)
            return 2
        spinner.add_node(node)
        spinner.spin()
    except ConfigError as exc:  # found once running (the recorder opens its bag lazily)
        print(f"{exe}: configuration error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        # rclpy's signal handler thread may still be triggering the registered SIGINT guard
        # conditions when the woken executor lands here; destroying the executor's one at
        # once raced it: "rcl_trigger_guard_condition() failed: guard condition handle not
        # from this implementation", then SIGSEGV (1 of 60 Ctrl-Cs of bag_replay). Let it
        # finish before tearing down.
        time.sleep(SIGINT_SETTLE)
    except Exception:
        # Ctrl-C whose KeyboardInterrupt Python swallowed in a finalizer: rclpy's handler had
        # already shut the context down, so the spin went on and failed on it ("failed to
        # initialize wait set: the given context is not valid", sim_bridge under load in a
        # fresh-clone CI, 2026-12-25). That is the shutdown; an error raised while the
        # context is still up is a real one.
        if rclpy.ok():
            raise
        time.sleep(SIGINT_SETTLE)
    finally:
        # Shut the executor down before the context: otherwise its __del__ (at exit) destroys
        # a signal guard condition the context shutdown already invalidated and prints
        # "InvalidHandle ... destruction was requested" (seen intermittently on Ctrl-C).
        if spinner is not None:
            # an executor already torn down by the signal has nothing left to shut down
            with contextlib.suppress(Exception):
                spinner.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        sys.unraisablehook = previous_hook
    return 0


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (its type name when it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _quiet_interrupts(
    previous: Callable[[Any], object],
) -> Callable[[Any], None]:
    """A ``sys.unraisablehook`` for `run_node`'s spin: a KeyboardInterrupt raised inside a
    finalizer (Ctrl-C landing in a ``__del__``, e.g. rclpy's ``Future.__del__``) cannot reach
    the spin loop, and Python would print it as "Exception ignored ... Traceback"; rclpy's
    signal handler has shut the context down by then, which ends the spin. Other unraisable
    exceptions go to `previous`."""

    def hook(unraisable: Any) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        previous(unraisable)

    return hook


class EventsSpinner:
    """rclpy's EventsExecutor, driven by ``spin_once`` until the context shuts down.

    With rclpy 7.1.5 (the pinned wheel) ``EventsExecutor.spin()`` delivered no callback at
    all and ignored SIGINT, for any node (reproduced with a one-subscription node), while
    ``spin_once(timeout)`` in a loop delivers every callback and returns on Ctrl-C (the
    context's shutdown wakes it: ExternalShutdownException, which run_node handles).
    Per callback it costs ≈ 33 µs of CPU against ≈ 150 µs for SingleThreadedExecutor
    (raw 3-topic flood at 1 kHz each, measured 2026 on this 2-core machine).
    """

    def __init__(self) -> None:
        import rclpy
        from rclpy.experimental import EventsExecutor

        self._context = rclpy.get_default_context()
        self._executor = EventsExecutor(context=self._context)

    def add_node(self, node: Any) -> None:
        self._executor.add_node(node)

    def spin(self) -> None:
        while self._context.ok():
            self._executor.spin_once(timeout_sec=0.1)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """Detach the nodes, then shut the executor down (run_node calls this before it
        destroys the node and the context): the C++ executor aborts the process when it is
        destroyed with entity callbacks still registered ("Destroying callback manager with
        callbacks remaining", 8 of 60 Ctrl-Cs right after start-up without this)."""
        for node in list(self._executor.get_nodes()):
            self._executor.remove_node(node)
        return bool(self._executor.shutdown(timeout_sec=timeout_sec))


def make_events_executor() -> Any:
    """:class:`EventsSpinner` unless ``BALANCE_EXECUTOR=single`` (rclpy's
    SingleThreadedExecutor; also the fallback for an rclpy without the experimental
    EventsExecutor). The nodes on the control path (estimator, gait, tracking) pass it to
    `run_node`; the bag nodes keep the SingleThreadedExecutor (the replay node's publishing
    thread lost messages under the EventsExecutor)."""
    import os

    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get("BALANCE_EXECUTOR", "events") == "single":
        return SingleThreadedExecutor()
    try:
        return EventsSpinner()
    except ImportError:  # pragma: no cover - an rclpy without rclpy.experimental
        return SingleThreadedExecutor()


def _make_executor() -> Any:
    """The default executor of `run_node`: rclpy's SingleThreadedExecutor
    (``BALANCE_EXECUTOR=events`` gives :class:`EventsSpinner`)."""
    import os

    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get("BALANCE_EXECUTOR", "single") == "events":
        return EventsSpinner()
    return SingleThreadedExecutor()

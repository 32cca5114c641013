"""ROS 2 node ``gait_node``: the fall–catch–repeat gait state machine publishing /gait/targets.

A thin adapter around :class:`~balance_estimators.gait.state_machine.GaitStateMachine`
(thesis section 3.2.1, leaning of Fig. 4.6b). Each ``/balance/estimate``
(balance_msgs/BalanceEstimate) is paired by stamp with the robot state it was computed from
(``/joint_states`` + ``/base_odom`` → Pinocchio q, v; ``/foot_contacts``) and answered with one
balance_msgs/GaitTargets on ``/gait/targets`` with the same stamp. The node computes what
``BalanceController.step`` computes in-process: the measured soles by forward kinematics,
the COM and its velocity from (q, v), the COP of the feet in contact, the balance points of
the estimate (on a straight walk, those of the ``/balance/estimate_walking`` with the
same stamp when the estimator publishes one: its ``momentum.walking_swing_leg`` points,
``input.walking_estimate``) and the latest ``/cmd_vel`` (geometry_msgs/Twist: linear x, y = desired COM
velocity in the walking heading frame, m/s — the feet's mean heading at reset, so the world
frame for a robot that starts facing +x, until it turns; linear y walks sideways, clipped to
``max_lateral_walk_speed``, less at forward speeds above half ``lateral_walk_forward_limit``,
and what is cut off counted (``lateral_cmd_vel_clipped``); angular z = yaw rate of that
heading, clipped to ``max_turn_rate`` (less when walking fast, ``turn_forward_limit``): while
walking the walk turns a step at a time, without
a walking speed the robot turns on the spot by turn steps, ``turn_step_angle``).

Parameters: every ``GaitParameters`` field (flat, transition thresholds by their own names;
defaults in the ``gait_node:`` section of ``config/gait.yaml``, changeable at run time and
checked by ``GaitParameters``, except the read-only ``STARTUP_ONLY`` ones the machine reads
only at start-up: ``push_observer_time_constant``, ``com_height``, ``ground_height``) plus the
node-only keys of its ``/**/gait_node:`` section.

Bad input never kills the node; each case is counted on ``/diagnostics`` (with the state,
stance, steps taken, steps back to the stance, the landing error of the last step and the
median over all steps — the sole centre at touchdown from where the foot was sent, m — the
walking heading, rad, and the machine's status) and logged at most every 5 s:

* an estimate with NaN/inf in its COM or balance points is dropped (the tick runs without it);
* an estimate, joint state or contacts that cannot be converted, or an estimate without a
  robot state within ``input.max_skew``, is dropped;
* no estimate for longer than ``estimate_timeout`` (stamp time): the machine is ticked on
  each further robot state without estimates, so it holds Stand (feet put down, COM over the
  support centre) and reports "estimate timeout" (``estimate_timeout`` counter, warning).
  The first estimate that arrives again stops these ticks (it is itself dropped if it is not
  newer than the last tick; the next one is used).
* estimates keep coming but without a valid point of the reference (the estimator's points
  are all invalid without odometry or contacts) for longer than ``estimate_timeout``: the
  machine holds Stand the same way ("estimate timeout"); each such tick is counted
  (``no_valid_estimate``, warning) while it lasts.

Time is the stamps' (simulation time from the sim bridge): the node answers a lockstep or
replayed stream exactly as a live one. A stamp that goes back (``/sim/reset``) is refused as
out of order until time passes the last tick again; restart the node after a reset.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gait.state_machine import (
    REFERENCES,
    WALK_REFERENCES,
    GaitParameters,
    landing_distances,
)
from balance_estimators.gait.transitions import TransitionParameters
from balance_estimators.nodes.common import (
    DiagnosticsCounter,
    ParamSpec,
    declare_parameters,
    future_stamp_text,
    log_up_when_spinning,
    make_events_executor,
    require_ros,
    run_node,
    subscribe_robot_state,
)
from balance_estimators.nodes.params import dataclass_specs, load_node_defaults

NODE_NAME = "gait_node"
EXE = "gait_node"
YAML_FILE = "gait.yaml"
STARTUP_ONLY = ("push_observer_time_constant", "com_height", "ground_height")
"""GaitParameters/TransitionParameters fields the state machine reads only when it is built
(its push observer: time constant, ground height) or reset (com_height): read-only here, since
a change at run time would be reported successful and never applied."""
GAIT_PARAMS = [
    *dataclass_specs(
        GaitParameters,
        exclude=("transitions",),
        choices={"reference": REFERENCES, "walk_reference": WALK_REFERENCES},
        read_only=STARTUP_ONLY[:2],
    ),
    *dataclass_specs(TransitionParameters, read_only=STARTUP_ONLY[2:]),
]
NODE_PARAMS = [
    ParamSpec(
        "robot_model",
        "robot description: bundled model (biped, humanoid) or MJCF path",
        read_only=True,
    ),
    ParamSpec("root_body", "floating-base body of the model", read_only=True),
    ParamSpec("feet.left", "left sole body (MJCF body = Pinocchio frame)", read_only=True),
    ParamSpec("feet.right", "right sole body (MJCF body = Pinocchio frame)", read_only=True),
    ParamSpec(
        "input.max_skew",
        "largest |stamp(estimate) - stamp(joint state, odometry, contacts)| accepted, s",
        min=0.0,
        max=10.0,
        read_only=True,
    ),
    ParamSpec(
        "input.walking_estimate",
        "pair each estimate with /balance/estimate_walking of the same stamp and use it on "
        "straight walks (false: /balance/estimate throughout)",
        read_only=True,
    ),
]
PARAMS = GAIT_PARAMS + NODE_PARAMS
GAIT_KEYS = frozenset(s.name for s in GAIT_PARAMS)


def landing_error_values(errors: Sequence[NDArray[np.float64]]) -> dict[str, str]:
    """/diagnostics values: the last step's landing error and the median over all steps [m]
    ("n/a" before the first step with a known target)."""
    norms = landing_distances(errors)
    if not norms.size:
        return {"last_landing_error_m": "n/a", "median_landing_error_m": "n/a"}
    return {
        "last_landing_error_m": f"{norms[-1]:.3f}",
        "median_landing_error_m": f"{float(np.median(norms)):.3f}",
    }


def gait_parameters(values: dict[str, Any]) -> GaitParameters:
    """GaitParameters from the node's flat parameter values (node-only keys ignored)."""
    return GaitParameters.from_mapping({k: v for k, v in values.items() if k in GAIT_KEYS})


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    import numpy as np
    from balance_msgs.msg import BalanceEstimate, GaitTargets
    from geometry_msgs.msg import Twist
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from balance_estimators.bags.convert import gait_targets_msg
    from balance_estimators.centroidal import centroidal_momentum_state
    from balance_estimators.errors import ConfigError, StateError
    from balance_estimators.gait.state_machine import FootGeometry, GaitInputs, GaitStateMachine
    from balance_estimators.gait.tracking import WholeBodyTracker
    from balance_estimators.nodes import inputs
    from balance_estimators.nodes.rosmsg import to_ros
    from balance_estimators.nodes.sync import StampSync, stamp_ns
    from balance_estimators.robot import load_robot
    from balance_estimators.support_polygon import sole_points_from_mjcf
    from sim_bridge.sim import resolve_model

    class GaitNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            library, node_only = load_node_defaults(NODE_NAME, YAML_FILE)
            p = declare_parameters(self, PARAMS, {**library, **node_only})
            self.values = p
            self.gait = gait_parameters(p)
            path = resolve_model(p["robot_model"])
            self.robot = load_robot(path, root_body=p["root_body"])
            self.feet = (p["feet.left"], p["feet.right"])
            left, right = (
                FootGeometry(np.asarray(sole_points_from_mjcf(path, body), dtype=float))
                for body in self.feet
            )
            self.machine = GaitStateMachine(self.gait, left, right)
            # The tracker is used for its forward kinematics of the soles only (measure_feet).
            self.kinematics = WholeBodyTracker(
                self.robot, left, right, left_frame=self.feet[0], right_frame=self.feet[1]
            )
            self.data = self.robot.model.createData()
            self.cmd_vel = np.zeros(3)
            # the walking estimate is best effort: while none has arrived it holds nothing
            # back, and an estimate overtaken by the next one goes without it
            self.walking = bool(p["input.walking_estimate"])
            self.sync = StampSync(
                ("joints", "odom", "contacts", *(("walking",) if self.walking else ())),
                round(p["input.max_skew"] * 1e9),
                best_effort=("walking",) if self.walking else (),
            )
            self.last_tick = -1
            self.last_estimate: int | None = None  # stamp of the last estimate (or first state)
            self.diag = DiagnosticsCounter(self, "estimates and targets")
            self.landing: tuple[tuple[int, int], dict[str, str]] = ((0, 0), {})
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self.pub = self.create_publisher(GaitTargets, "/gait/targets", qos)
            subscribe_robot_state(self, self.sync, qos, self.drain, self.on_joint_stamp)
            self.create_subscription(BalanceEstimate, "/balance/estimate", self.on_estimate, qos)
            if self.walking:
                self.create_subscription(
                    BalanceEstimate, "/balance/estimate_walking", self.on_walking_estimate, qos
                )
            self.create_subscription(Twist, "/cmd_vel", self.on_cmd_vel, 10)
            self.add_on_set_parameters_callback(self.on_set_parameters)
            up = (
                f"{NODE_NAME} up: {self.robot.model.name}, feet {list(self.feet)}, "
                f"reference {self.gait.reference} (walking {self.gait.walk_reference}), stepping "
                f"{'on' if self.gait.stepping_enabled else 'off'}, "
                f"estimate timeout {self.gait.estimate_timeout:g} s"
            )
            log_up_when_spinning(self, up)

        # ------------------------------------------------------------ parameters
        def on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
            new = dict(self.values)
            new.update({q.name: q.value for q in params})
            try:
                gait = gait_parameters(new)
            except (ConfigError, TypeError, ValueError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            self.values = new
            self.gait = gait
            self.machine.params = gait
            return SetParametersResult(successful=True)

        # ------------------------------------------------------------ inputs
        def on_joint_stamp(self, stamp: int) -> None:
            if self.last_estimate is None:
                self.last_estimate = stamp  # the timeout runs from the first robot state

        def on_estimate(self, msg: Any) -> None:
            stamp = stamp_ns(msg.header.stamp)
            # Any estimate, even one refused below, shows the estimator is alive: the watchdog
            # stops, and the next estimate (stamped after the watchdog's last tick) is used.
            problem = self.sync.trigger(stamp, msg)
            if problem == "future_displaced":  # the dropped ones had set it far ahead
                self.last_estimate = stamp
                self.diag.count("future_stamp", future_stamp_text("estimate", stamp, self.sync))
            else:
                self.last_estimate = max(self.last_estimate or stamp, stamp)
            if problem == "out_of_order":
                self.diag.count(
                    "out_of_order", "estimate not newer than the previous tick: dropped"
                )
            elif problem == "overflow":
                self.diag.count("no_state", "no robot state matched an estimate in time: dropped")
            self.drain()

        def on_walking_estimate(self, msg: Any) -> None:
            self.sync.add("walking", stamp_ns(msg.header.stamp), msg)
            self.drain()

        def on_cmd_vel(self, msg: Any) -> None:
            v = np.array([msg.linear.x, msg.linear.y, msg.angular.z], dtype=float)
            if not np.all(np.isfinite(v)):
                self.diag.count("bad_cmd_vel", f"/cmd_vel must be finite; got {v.tolist()}")
                return
            self.cmd_vel = v

        # ------------------------------------------------------------ ticks
        def drain(self) -> None:
            for m in self.sync.ready():
                walking = m.others.pop("walking", None)
                if any(v is None for v in m.others.values()):
                    missing = [k for k, v in m.others.items() if v is None]
                    self.diag.count(
                        "no_state",
                        f"no {missing} within input.max_skew of an estimate: dropped",
                    )
                    continue
                estimates = self._estimates(m.trigger)
                walking_estimates = None
                if walking is not None and stamp_ns(walking.header.stamp) == m.stamp:
                    walking_estimates = self._estimates(walking) or None
                elif self.walking and self.sync.newest("walking") is not None:
                    self.diag.count(
                        "no_walking_estimate",
                        "no /balance/estimate_walking with the estimate's stamp: "
                        "/balance/estimate serves while walking this tick",
                    )
                self.tick(m.stamp, m.others, estimates, walking_estimates)
            self._watchdog()

        def _estimates(self, msg: Any) -> dict[str, Any]:
            """The balance points of ``msg``, or {} (dropped, counted) when it is malformed."""
            try:
                inputs.vector(msg.com, "estimate COM")
                inputs.vector(msg.com_velocity, "estimate COM velocity")
                for name in inputs.POINTS:
                    inputs.vector(getattr(msg, name).point, f"estimate {name} point")
            except StateError as exc:
                self.diag.count("bad_estimate", f"estimate dropped: {exc}")
                return {}
            return inputs.reference_samples(msg)

        def _watchdog(self) -> None:
            """No estimate for longer than estimate_timeout: tick on the newest robot state."""
            newest = self.sync.newest("joints")
            if newest is None or self.last_estimate is None:
                return
            stamp = newest[0]
            timeout = round(self.gait.estimate_timeout * 1e9)
            if stamp <= self.last_tick or stamp - self.last_estimate <= timeout:
                return
            others: dict[str, Any] = {"joints": newest[1]}
            for topic in ("odom", "contacts"):
                best, wait = self.sync.match(topic, stamp)
                if wait:
                    return
                if best is None:
                    return  # no robot state to hold Stand with; the next one may have it
                others[topic] = best
            self.diag.count(
                "estimate_timeout",
                f"no /balance/estimate for {(stamp - self.last_estimate) * 1e-9:.3f} s "
                f"(> estimate_timeout {self.gait.estimate_timeout:g} s): holding Stand",
            )
            self.sync.last_trigger = max(self.sync.last_trigger, stamp)
            while self.sync.pending and self.sync.pending[0][0] <= stamp:
                self.sync.pending.popleft()
                self.diag.count("out_of_order", "estimate older than a timeout tick: dropped")
            self.sync.prune(stamp)
            self.tick(stamp, others, {}, timed_out=True)

        def landing_values(self) -> dict[str, str]:
            """landing_error_values, recomputed only when a step has landed (or the machine
            was reset: a new list)."""
            errors = self.machine.landing_errors
            key = (id(errors), len(errors))
            if key != self.landing[0]:
                self.landing = (key, landing_error_values(errors))
            return self.landing[1]

        def tick(
            self,
            stamp: int,
            msgs: dict[str, Any],
            estimates: dict[str, Any],
            walking_estimates: dict[str, Any] | None = None,
            *,
            timed_out: bool = False,
        ) -> None:
            """One state-machine update at ``stamp`` from the matched messages (``timed_out``:
            a watchdog tick without an estimate, counted as ``estimate_timeout`` already)."""
            if stamp <= self.last_tick:
                self.diag.count("out_of_order", "tick not newer than the previous one: dropped")
                return
            try:
                state = inputs.robot_state(self.robot, msgs["joints"], msgs["odom"])
            except StateError as exc:
                self.diag.count("bad_joint_state", f"robot state dropped: {exc}")
                return
            try:
                contacts, cop = inputs.contact_samples(msgs["contacts"], self.feet)
            except StateError as exc:
                self.diag.count("bad_contacts", f"foot contacts dropped: {exc}")
                return
            self.last_tick = stamp
            left, right = self.kinematics.measure_feet(state.q, contacts)
            model, data = self.robot.model, self.data
            com, com_v, spin = centroidal_momentum_state(model, data, state.q, state.v)
            targets = self.machine.update(
                GaitInputs(
                    time=stamp * 1e-9,
                    com=com,
                    com_velocity=com_v,
                    specific_angular_momentum=spin,
                    left=left,
                    right=right,
                    cop=cop,
                    estimates=estimates,
                    cmd_vel=self.cmd_vel.copy(),
                    walking_estimates=walking_estimates,
                )
            )
            self.pub.publish(to_ros(GaitTargets, gait_targets_msg(targets, stamp)))
            self.diag.count("ok_targets")
            if not targets.estimate_ok and not timed_out:
                self.diag.count(
                    "no_valid_estimate",
                    f"no valid {targets.reference_estimator} point in /balance/estimate "
                    "(or /balance/estimate_walking while walking) within "
                    f"estimate_timeout {self.gait.estimate_timeout:g} s (the estimator's points "
                    "are invalid: no odometry or foot contacts?): holding Stand",
                )
            if targets.status == "lateral cmd_vel clipped":
                self.diag.count(
                    "lateral_cmd_vel_clipped",
                    "cmd_vel across the robot's heading is clipped to max_lateral_walk_speed "
                    f"({self.machine.params.max_lateral_walk_speed} m/s), tapering to none at "
                    f"{self.machine.params.lateral_walk_forward_limit} m/s forward",
                )
            self.diag.values.update(
                state=targets.state_name,
                stance_foot=targets.stance_foot.label,
                swing_foot=targets.swing_foot.label,
                steps_taken=str(targets.steps_taken),
                realign_steps=str(self.machine.realign_steps),
                turn_steps=str(self.machine.turn_steps),
                realign_timeouts=str(self.machine.realign_timeouts),
                heading_rad=f"{self.machine.heading:.4f}",
                **self.landing_values(),
                status=targets.status,
                reference=targets.reference_estimator,
            )

    return GaitNode()


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation gait_node``)."""
    require_ros(EXE)
    return run_node(EXE, make_node, executor=make_events_executor)


if __name__ == "__main__":
    sys.exit(main())

"""ROS 2 node ``tracking_node``: whole-body tracking of /gait/targets into /joint_commands.

A thin adapter around :class:`~balance_estimators.gait.tracking.WholeBodyTracker`
(prioritized differential IK, feet at priority 1, COM and pelvis at 2, posture at 3, plus
static feed-forward; Fig. 4.6b "IK + servos"; or, with ``controller: qp``, joint torques
from the momentum QP of ``control/momentum_qp.py`` with the IK's reference as its posture). Each balance_msgs/GaitTargets on
``/gait/targets`` is paired by stamp with the robot state it answers (``/joint_states`` +
``/base_odom`` → Pinocchio q; ``/foot_contacts``) and answered with one command on
``/joint_commands`` (sensor_msgs/JointState, as the sim bridge's servos take it: ``name`` in
model joint order, ``position`` targets in rad, ``velocity`` targets in rad/s, ``effort``
feed-forward in N·m; stamped like the targets). The control rate is the targets' rate; the
IK integrates over ``dt`` per command, so ``dt`` must equal the period of the robot state
(``sim_bridge`` ``publish_every`` × ``timestep``); a different stamp interval is counted as
``rate_mismatch``.

Parameters: ``robot_model`` and every ``IkParameters`` field in the ``tracking_node:`` section of
``config/tracking.yaml`` (read-only), node-only keys in its ``/**/tracking_node:`` section.

Bad input never leaves the node as NaN and never stops the command stream:

* targets, joint states or contacts with NaN/inf or malformed fields, or targets without a
  robot state within ``input.max_skew``, are dropped and counted; the last good command is
  held (same positions and efforts, zero velocities) so the servos keep their posture and a
  lockstep simulation keeps stepping;
* a command with any non-finite number is replaced by the held one (``nonfinite_command``);
* every IK flag (joint limit, velocity limit, infeasible, deviation limit) is counted on
  ``/diagnostics`` (key ``ik_<flag>``) with the last status and feet residual; commanded
  positions are clipped to the model's joint limits (a clip the IK did not already do is
  counted as ``clamped_output``).
"""

from __future__ import annotations

import sys
from typing import Any

from balance_estimators.control.momentum_qp import QpParameters
from balance_estimators.control.whole_body_ik import IkParameters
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

NODE_NAME = "tracking_node"
EXE = "tracking_node"
YAML_FILE = "tracking.yaml"
SUPPORT_ERROR: dict[str, bool | str] = {"single_support": True, "always": "all", "never": False}
IK_PARAMS = [
    ParamSpec(
        "robot_model",
        "robot description: bundled model name (biped, humanoid) or MJCF path",
        read_only=True,
    ),
    *(
        ParamSpec(s.name, s.description, choices=s.choices, read_only=True)
        for s in dataclass_specs(
            IkParameters, choices={"linearize_at": ("internal", "measured", "hybrid")}
        )
    ),
]
NODE_PARAMS = [
    ParamSpec("root_body", "floating-base body of the model", read_only=True),
    ParamSpec("feet.left", "left sole body (MJCF body = Pinocchio frame)", read_only=True),
    ParamSpec("feet.right", "right sole body (MJCF body = Pinocchio frame)", read_only=True),
    ParamSpec(
        "input.max_skew",
        "largest |stamp(targets) - stamp(joint state, odometry, contacts)| accepted, s",
        min=0.0,
        max=10.0,
        read_only=True,
    ),
    ParamSpec("feedforward", "add static gravity torques at the commanded posture", read_only=True),
    ParamSpec(
        "support_error",
        "servo the measured pose error of the loaded feet: in single support, always, never",
        choices=tuple(SUPPORT_ERROR),
        read_only=True,
    ),
    ParamSpec(
        "adaptive_height_priority",
        "COM height at IK level 2 in single support, 3 otherwise",
        read_only=True,
    ),
]
QP_PARAMS = [
    ParamSpec(
        "controller",
        "ik: IK reference + static feed-forward on the servos; qp: momentum QP joint torques "
        "with contact forces (control/momentum_qp.py), the IK reference as its posture task",
        choices=("ik", "qp"),
        read_only=True,
    ),
    ParamSpec(
        "swing_leg_ik",
        "with the qp controller, servo the swing leg to the IK reference in single support",
        read_only=True,
    ),
    *(
        ParamSpec(s.name, s.description, read_only=True)
        for s in dataclass_specs(QpParameters, exclude=("dt",), prefix="qp.")
    ),
]
PARAMS = IK_PARAMS + NODE_PARAMS + QP_PARAMS
IK_KEYS = frozenset(s.name for s in IK_PARAMS) - {"robot_model"}
QP_KEYS = frozenset(s.name for s in QP_PARAMS) - {"controller", "swing_leg_ik"}


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    import numpy as np
    from balance_msgs.msg import GaitTargets
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from balance_estimators.control.momentum_qp import QpStatus
    from balance_estimators.control.whole_body_ik import IkStatus
    from balance_estimators.errors import ConfigError, StateError
    from balance_estimators.gait.state_machine import FootGeometry
    from balance_estimators.gait.tracking import WholeBodyTracker
    from balance_estimators.nodes import inputs
    from balance_estimators.nodes.sync import StampSync, stamp_ns
    from balance_estimators.robot import load_robot
    from balance_estimators.support_polygon import sole_points_from_mjcf
    from sim_bridge.sim import resolve_model

    flags = [f for f in IkStatus if f is not IkStatus.OK]
    qp_flags = [f for f in QpStatus if f is not QpStatus.OK]

    class TrackingNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            library, node_only = load_node_defaults(NODE_NAME, YAML_FILE)
            p = declare_parameters(self, PARAMS, {**library, **node_only})
            try:
                ik = IkParameters.from_mapping({k: p[k] for k in IK_KEYS})
            except TypeError as exc:
                raise ConfigError(f"IK parameters: {exc}") from None
            qp = QpParameters.from_mapping(
                {"dt": ik.dt, **{k.removeprefix("qp."): p[k] for k in QP_KEYS}}
            )
            path = resolve_model(p["robot_model"])
            self.robot = load_robot(path, root_body=p["root_body"])
            self.feet = (p["feet.left"], p["feet.right"])
            left, right = (
                FootGeometry(np.asarray(sole_points_from_mjcf(path, body), dtype=float))
                for body in self.feet
            )
            self.tracker = WholeBodyTracker(
                self.robot,
                left,
                right,
                ik,
                left_frame=self.feet[0],
                right_frame=self.feet[1],
                feedforward=bool(p["feedforward"]),
                measured_support_error=SUPPORT_ERROR[p["support_error"]],
                adaptive_height_priority=bool(p["adaptive_height_priority"]),
                controller=p["controller"],
                qp=qp,
                swing_leg_ik=bool(p["swing_leg_ik"]),
            )
            self.dt = round(ik.dt * 1e9)
            model = self.robot.model
            idx_q = np.array([j.idx_q for j in self.robot.joints], dtype=int)
            self.lower = np.asarray(model.lowerPositionLimit, dtype=float)[idx_q]
            self.upper = np.asarray(model.upperPositionLimit, dtype=float)[idx_q]
            self.names = list(self.tracker.joint_names)
            self.held: tuple[Any, Any] | None = None  # last good (positions, efforts)
            self.last_stamp: int | None = None
            self.sync = StampSync(("joints", "odom", "contacts"), round(p["input.max_skew"] * 1e9))
            self.diag = DiagnosticsCounter(self, "targets and commands")
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self.pub = self.create_publisher(JointState, "/joint_commands", qos)
            subscribe_robot_state(self, self.sync, qos, self.drain)
            self.create_subscription(GaitTargets, "/gait/targets", self.on_targets, qos)
            up = (
                f"{NODE_NAME} up: {model.name} ({len(self.names)} joints), feet "
                f"{list(self.feet)}, IK dt {ik.dt:g} s, linearize at {ik.linearize_at}, "
                f"controller {p['controller']}"
            )
            log_up_when_spinning(self, up)

        def on_targets(self, msg: Any) -> None:
            stamp = stamp_ns(msg.header.stamp)
            problem = self.sync.trigger(stamp, msg)
            if problem == "future_displaced":
                self.diag.count("future_stamp", future_stamp_text("targets", stamp, self.sync))
            elif problem == "out_of_order":
                self.diag.count("out_of_order", "targets not newer than the previous: dropped")
            elif problem == "overflow":
                self.diag.count("no_state", "no robot state matched targets in time: dropped")
            self.drain()

        def drain(self) -> None:
            for m in self.sync.ready():
                self.tick(m.stamp, m.trigger, m.others)

        def tick(self, stamp: int, msg: Any, others: dict[str, Any]) -> None:
            """Targets + matched robot state → one command (or the held one)."""
            if self.last_stamp is not None and stamp - self.last_stamp != self.dt:
                self.diag.count(
                    "rate_mismatch",
                    f"targets {(stamp - self.last_stamp) * 1e-9:.6f} s apart; the IK "
                    f"integrates dt = {self.dt * 1e-9:g} s per command",
                )
            self.last_stamp = stamp
            missing = [k for k, v in others.items() if v is None]
            if missing:
                self.diag.count("no_state", f"no {missing} within input.max_skew of targets")
                return self.hold(stamp)
            try:
                targets = inputs.gait_targets(msg, stamp * 1e-9)
            except StateError as exc:
                self.diag.count("bad_targets", f"/gait/targets dropped: {exc}")
                return self.hold(stamp)
            try:
                state = inputs.robot_state(self.robot, others["joints"], others["odom"])
                contacts, _ = inputs.contact_samples(others["contacts"], self.feet)
            except StateError as exc:
                self.diag.count("bad_state", f"robot state dropped: {exc}")
                return self.hold(stamp)
            left, right = self.tracker.measure_feet(state.q, contacts)
            cmd = self.tracker.track(state.q, targets, left, right, state.v)
            raised = [str(f.name) for f in flags if cmd.ik.status & f]
            for name in raised:
                self.diag.count(f"ik_{name.lower()}")
            self.diag.values.update(
                ik_status="|".join(raised) or "OK", feet_residual=f"{cmd.ik.feet_residual:.6g}"
            )
            if cmd.qp is not None:
                qp_raised = [str(f.name) for f in qp_flags if cmd.qp.status & f]
                for name in qp_raised:
                    self.diag.count(f"qp_{name.lower()}")
                self.diag.values.update(
                    qp_status="|".join(qp_raised) or "OK", qp_iterations=str(cmd.qp.iterations)
                )
            values = (cmd.positions, cmd.velocities, cmd.efforts)
            if not all(np.all(np.isfinite(v)) for v in values):
                self.diag.count("nonfinite_command", "IK command had NaN/inf: held")
                return self.hold(stamp)
            positions = np.clip(cmd.positions, self.lower, self.upper)
            if np.any(positions != cmd.positions):
                self.diag.count("clamped_output", "IK command beyond the joint limits: clipped")
            self.held = (positions, cmd.efforts)
            self.publish(stamp, positions, cmd.velocities, cmd.efforts)
            self.diag.count("ok_commands")

        def hold(self, stamp: int) -> None:
            """Repeat the last good command with zero velocity (nothing before the first)."""
            if self.held is None:
                return
            positions, efforts = self.held
            self.publish(stamp, positions, np.zeros(len(positions)), efforts)
            self.diag.count("held_commands")

        def publish(self, stamp: int, positions: Any, velocities: Any, efforts: Any) -> None:
            out = JointState(name=self.names)
            out.header.stamp.sec, out.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            out.position = [float(x) for x in positions]
            out.velocity = [float(x) for x in velocities]
            out.effort = [float(x) for x in efforts]
            self.pub.publish(out)

    return TrackingNode()


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation tracking_node``)."""
    require_ros(EXE)
    return run_node(EXE, make_node, executor=make_events_executor)


if __name__ == "__main__":
    sys.exit(main())

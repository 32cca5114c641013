"""ROS 2 node ``estimator_node``: every balance point, every control tick.

Subscribes ``/joint_states`` (sensor_msgs/JointState), ``/base_odom`` (nav_msgs/Odometry, twist
in the child frame per REP 105) and ``/foot_contacts`` (balance_msgs/FootContacts). Each joint
state triggers one estimate from the latest odometry and contacts, published as
``balance_msgs/BalanceEstimate`` on ``/balance/estimate`` (same stamp as the joint state), the
same on ``/balance/estimate_walking`` with the ``momentum.walking_swing_leg`` model (the points
``gait_node`` steps onto while walking; they differ only in single support), one
``geometry_msgs/PointStamped`` per point on ``/balance/<name>``, ``visualization_msgs/MarkerArray``
on ``/balance/markers`` (every ``publish.markers_every``-th estimate) and counters on
``/diagnostics``.

Bad input never kills the node: a malformed joint state (unknown/missing joints, mismatched
lengths, NaN/inf) or an out-of-order stamp is dropped; missing, stale or skewed odometry or
contacts give an estimate whose points are all invalid (status INVALID_INPUT or NO_CONTACT).
Each case is counted on /diagnostics and logged at most every 5 s; bytes that are not a
readable message of the topic's type are dropped and counted as ``bad_message``.

Hot path (1 kHz input): the subscriptions are raw (CDR bytes), decoded by
:mod:`balance_estimators.nodes.cdr` (joint names parsed once per layout); the joint-name map
to (q, v) is built once per name order (:mod:`balance_estimators.nodes.joint_map`, same rules
as ``state_from_joint_state``); the estimate and the PointStamped topics are published as CDR
bytes (PointStamped only while someone subscribes); the start-up heap is frozen out of the
cyclic GC. The executor is rclpy's EventsExecutor driven by ``spin_once`` (:class:`~balance_estimators.nodes.common.EventsSpinner`;
``BALANCE_EXECUTOR=single`` selects SingleThreadedExecutor). Figures:
``benchmarks/bench_estimator_node.py``.
"""

from __future__ import annotations

import gc
import math
import sys
from typing import Any

from balance_estimators.errors import StateError
from balance_estimators.nodes.common import (
    DiagnosticsCounter,
    ParamSpec,
    declare_parameters,
    future_stamp_text,
    load_defaults,
    log_up_when_spinning,
    make_events_executor,
    require_ros,
    run_node,
)

NODE_NAME = "estimator_node"
EXE = "estimator_node"
SOLE = "sole corners in the foot body frame, flat [x, y, z, ...] m; [] = from the model's sole geometry"
# Every parameter is read at start-up (the estimator, its kernels and the synchronizer are
# built from them), so all are read-only: a change at run time would be reported successful
# and do nothing. Restart the node to change one.
PARAMS = [
    ParamSpec(
        "robot_model",
        "robot description: bundled model (biped, humanoid) or MJCF/URDF path",
        read_only=True,
    ),
    ParamSpec("root_body", "floating-base body of the model", read_only=True),
    ParamSpec(
        "enabled_estimators",
        "balance points to compute (others are published DISABLED)",
        read_only=True,
    ),
    ParamSpec("gravity", "gravitational acceleration g, m/s^2", min=0.1, max=100.0, read_only=True),
    ParamSpec(
        "feet.sole_model",
        "the robot_model the feet.*.sole corners belong to; for another model the soles come "
        "from its own sole geometry ('' = the corners for any model)",
        read_only=True,
    ),
    ParamSpec("feet.left.body", "left sole body name", read_only=True),
    ParamSpec("feet.left.sole", SOLE, read_only=True),
    ParamSpec("feet.right.body", "right sole body name", read_only=True),
    ParamSpec("feet.right.sole", SOLE, read_only=True),
    ParamSpec(
        "contact.min_normal_force",
        "a foot is in contact above this normal force, N",
        min=0.0,
        max=1e4,
        read_only=True,
    ),
    ParamSpec(
        "dcm.time_constant",
        "DCM time constant b in xi = C + b v_C, s (0: sqrt(h/g))",
        min=0.0,
        max=10.0,
        read_only=True,
    ),
    ParamSpec(
        "ground.type", "ground model", choices=("flat", "inclined", "regions"), read_only=True
    ),
    ParamSpec("ground.height", "flat ground height, m", min=-100.0, max=100.0, read_only=True),
    ParamSpec("ground.point", "a point of the inclined plane, m", read_only=True),
    ParamSpec("ground.normal", "normal of the inclined plane (unit, z > 0)", read_only=True),
    ParamSpec(
        "fpe.plane_normal", "horizontal normal of the planar FPE's vertical plane", read_only=True
    ),
    ParamSpec(
        "fpe.plane_frame", "frame of fpe.plane_normal", choices=("world", "base"), read_only=True
    ),
    ParamSpec(
        "fpe.phi_max",
        "bound of the FPE leg angle phi, rad (eq. 2.10)",
        min=0.01,
        max=1.55,
        read_only=True,
    ),
    ParamSpec(
        "sfpe.alpha_max",
        "bound of the SFPE half leg separation alpha, rad (eq. 4.14)",
        min=0.01,
        max=1.55,
        read_only=True,
    ),
    ParamSpec(
        "sfpe.final_theta",
        "SFPE desired final leg angle theta*, rad (walking: != 0)",
        min=-1.5,
        max=1.5,
        read_only=True,
    ),
    ParamSpec(
        "sfpe.final_omega",
        "SFPE desired final angular rate omega*, rad/s (walking: != 0)",
        min=-20.0,
        max=20.0,
        read_only=True,
    ),
    ParamSpec(
        "sfpe.angular_momentum",
        "SFPE momenta: thesis rigid-body form or measured about A0",
        choices=("thesis", "measured"),
        read_only=True,
    ),
    ParamSpec(
        "momentum.swing_leg",
        "single support: balance points from the whole robot's momentum (moving, the thesis) "
        "or with the lifted leg's joints held still (locked) or its sideways momentum removed "
        "(lateral)",
        choices=("moving", "locked", "lateral"),
        read_only=True,
    ),
    ParamSpec(
        "momentum.walking_swing_leg",
        "swing-leg model of a second estimate on /balance/estimate_walking, which gait_node "
        "steps onto while walking: moving, locked or lateral, optionally per estimator as "
        "'<model>,<estimator>=<model>...' (default 'lateral,sfpe=locked'; empty: not published)",
        read_only=True,
    ),
    ParamSpec(
        "input.max_skew",
        "largest |stamp(joint_states) - stamp(odometry or contacts)| accepted, s",
        min=0.0,
        max=10.0,
        read_only=True,
    ),
    ParamSpec(
        "input.require_contacts",
        "without /foot_contacts: true = estimate invalid, false = assume both feet down",
        read_only=True,
    ),
    ParamSpec(
        "publish.points",
        "publish each point as geometry_msgs/PointStamped on /balance/<name>",
        read_only=True,
    ),
    ParamSpec(
        "publish.markers",
        "publish visualization_msgs/MarkerArray on /balance/markers",
        read_only=True,
    ),
    ParamSpec(
        "publish.markers_every",
        "publish markers every N estimates",
        min=1,
        max=100000,
        read_only=True,
    ),
]


def make_node() -> Any:
    """Build the node (rclpy imported here, after the set-up check)."""
    import numpy as np
    from balance_msgs.msg import BalanceEstimate, FootContacts
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    from balance_estimators.bags.convert import balance_markers_msg
    from balance_estimators.nodes.cdr import (
        BalanceEstimateEncoder,
        CdrError,
        FootContactsData,
        JointStateData,
        JointStateDecoder,
        OdometryData,
        decode_foot_contacts,
        decode_odometry,
        encode_point_stamped,
    )
    from balance_estimators.nodes.joint_map import JointMapCache
    from balance_estimators.nodes.rosmsg import to_ros
    from balance_estimators.nodes.sync import StampSync
    from balance_estimators.robot import load_robot
    from balance_estimators.suite import ESTIMATORS, BalanceEstimator, config_from_params
    from sim_bridge.sim import resolve_model

    class EstimatorNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            p = declare_parameters(self, PARAMS, load_defaults(NODE_NAME, "estimator.yaml"))
            self.p = p
            robot = load_robot(resolve_model(p["robot_model"]), root_body=p["root_body"])
            self.estimator = BalanceEstimator(robot, config_from_params(p))
            self.estimator.warm_up()  # compile / load the numba kernels before any input arrives
            walking = str(p["momentum.walking_swing_leg"])
            # the walking estimate: another model's points (the same in double support), or the
            # same points again when the models agree (None)
            self.walk_estimator = self.estimator.with_swing_leg(walking)
            self.joint_maps = JointMapCache(robot)
            self.js_decoder = JointStateDecoder()
            self.encoder = BalanceEstimateEncoder()
            self.diag = DiagnosticsCounter(self, "input and estimates")
            # 1 s of 1 kHz input buffered: bursts (replay, start-up) are absorbed, not dropped
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self.pub = self.create_publisher(BalanceEstimate, "/balance/estimate", qos)
            self.walk_pub = (
                self.create_publisher(BalanceEstimate, "/balance/estimate_walking", qos)
                if walking
                else None
            )
            self.point_pubs = (
                {n: self.create_publisher(PointStamped, f"/balance/{n}", qos) for n in ESTIMATORS}
                if p["publish.points"]
                else {}
            )
            self.marker_pub = (
                self.create_publisher(MarkerArray, "/balance/markers", 10)
                if p["publish.markers"]
                else None
            )
            # Approximate-time synchronizer: each joint state waits (bounded) for the odometry
            # and contacts whose stamps lie within input.max_skew of its own.
            # Odometry and contacts are kept (stamp, data) in a StampSync until no pending or
            # future joint state can match them any more: the executor may drain the three
            # topics at different speeds, so a fixed short history would evict matches still
            # needed. Without input.require_contacts, contacts that never come hold nothing up.
            self.sync = StampSync(
                ("odom", "contacts"),
                int(p["input.max_skew"] * 1e9),
                optional=() if p["input.require_contacts"] else ("contacts",),
            )
            self.markers_every = int(p["publish.markers_every"])
            self.count = 0
            # raw=True: the callbacks get the CDR bytes, decoded by balance_estimators.nodes.cdr
            self.create_subscription(
                JointState, "/joint_states", self.on_joint_states, qos, raw=True
            )
            self.create_subscription(Odometry, "/base_odom", self.on_odom, qos, raw=True)
            self.create_subscription(
                FootContacts, "/foot_contacts", self.on_contacts, qos, raw=True
            )
            foot_names = [f.body for f in self.estimator.config.feet]
            self.feet = foot_names
            # Everything built so far (rclpy, numba, Pinocchio: ~160k objects) lives as long as
            # the node; frozen out of the cyclic GC, whose full collections would otherwise
            # stall the input stream for ~80 ms every few tens of seconds (measured).
            gc.collect()
            gc.freeze()
            self._up = (
                f"{NODE_NAME} up: {robot.model.name} ({robot.model.nv} dof, {robot.mass:.2f} kg), "
                f"feet {foot_names}, estimators {list(p['enabled_estimators'])}"
            )
            # " up" is logged from the first spin, once the executor holds the node: a Ctrl-C
            # on seeing it then never meets the executor while it registers the node's
            # callbacks (which aborted the process in 1 of ~10 immediate Ctrl-Cs)
            log_up_when_spinning(self, self._up)

        def _decode(self, raw: bytes, decode: Any, cls: Any) -> Any:
            """``decode(raw)``; another CDR flavour goes through rclpy's (de)serializer first;
            unreadable bytes are counted (``bad_message``) and give None."""
            try:
                try:
                    return decode(raw)
                except CdrError as exc:
                    if not exc.unsupported:
                        raise
                    return decode(serialize_message(deserialize_message(raw, cls)))
            except Exception as exc:  # CdrError, or rclpy's deserializer on garbage
                self.diag.count("bad_message", f"{cls.__name__} message dropped: {exc}")
                return None

        def on_odom(self, raw: bytes) -> None:
            odom = self._decode(raw, decode_odometry, Odometry)
            if odom is not None:
                self.sync.add("odom", odom.stamp, odom)
                self.drain()

        def on_contacts(self, raw: bytes) -> None:
            contacts = self._decode(raw, decode_foot_contacts, FootContacts)
            if contacts is not None:
                self.sync.add("contacts", contacts.stamp, contacts)
                self.drain()

        def on_joint_states(self, raw: bytes) -> None:
            js = self._decode(raw, self.js_decoder.decode, JointState)
            if js is None:
                return
            problem = self.sync.trigger(js.stamp, js)
            if problem == "out_of_order":
                self.diag.count(
                    "out_of_order", "joint state not newer than the previous one: dropped"
                )
                return
            if problem == "overflow":
                self.diag.count(
                    "no_odometry", "no /base_odom matched a joint state in time: dropped"
                )
            elif problem == "future_displaced":
                text = future_stamp_text("joint state", js.stamp, self.sync)
                self.diag.count("future_stamp", text)
            self.drain()

        def drain(self) -> None:
            """Estimate every pending joint state whose odometry and contacts have arrived."""
            for m in self.sync.ready():
                odom = m.others["odom"]
                if odom is None:
                    self.diag.count(
                        "no_odometry",
                        "no /base_odom within input.max_skew of a joint state: dropped",
                    )
                    continue
                self.process(m.trigger, odom, m.others["contacts"])

        def _contacts(self, c: FootContactsData | None) -> tuple[tuple[bool, bool], Any] | None:
            """(left, right) in contact and the combined COP (or None); None if unusable."""
            if c is None:
                if self.p["input.require_contacts"]:
                    self.diag.count(
                        "no_contacts", "no /foot_contacts within input.max_skew: estimate invalid"
                    )
                    return None
                self.diag.count("assumed_contacts")
                return (True, True), None
            bad = [
                f.name
                for f in c.feet
                if f.in_contact
                and f.name in self.feet
                and not (all(map(math.isfinite, f.wrench)) and all(map(math.isfinite, f.cop)))
            ]
            if bad:
                self.diag.count(
                    "bad_contacts",
                    f"/foot_contacts: non-finite wrench or COP of {bad} in contact: "
                    + (
                        "estimate invalid"
                        if self.p["input.require_contacts"]
                        else "both feet assumed"
                    ),
                )
                return None if self.p["input.require_contacts"] else ((True, True), None)
            flags = [False, False]
            fz_sum, cx, cy, cz = 0.0, 0.0, 0.0, 0.0
            for f in c.feet:
                if f.in_contact and f.name in self.feet:
                    flags[self.feet.index(f.name)] = True
                    fz = max(f.wrench[2], 0.0)
                    fz_sum += fz
                    cx, cy, cz = cx + fz * f.cop[0], cy + fz * f.cop[1], cz + fz * f.cop[2]
            ok = math.isfinite(cx + cy + cz) and fz_sum > 0.0
            cop = np.array([cx / fz_sum, cy / fz_sum, cz / fz_sum]) if ok else None
            return (flags[0], flags[1]), cop

        def process(
            self, js: JointStateData, odom: OdometryData, contact_msg: FootContactsData | None
        ) -> None:
            try:
                jmap = self.joint_maps.get(js.names)
                state = jmap.state(js.position, js.velocity, odom.pose, odom.twist)
            except StateError as exc:
                self.diag.count("bad_joint_state", f"joint state dropped: {exc}")
                return
            contacts = self._contacts(contact_msg)
            walk = None  # the walking estimate, when it is not `result`
            if contacts is None:
                result = self.estimator.estimate(state.q, state.v, (False, False), None)
                result = result._replace(**{n: _invalid(getattr(result, n)) for n in ESTIMATORS})
            else:
                result = self.estimator.estimate(state.q, state.v, contacts[0], contacts[1])
                if self.walk_estimator is not None:
                    walk = self.walk_estimator.reestimate(result, state.q, state.v, *contacts)
            self.diag.count("ok_estimates")
            self.publish(result, js.stamp, walk)

        def publish(self, result: Any, stamp: int, walking: Any = None) -> None:
            """`result` on /balance/estimate (and its points, markers); the walking estimate,
            `walking` or else `result` itself, on /balance/estimate_walking."""
            data = self.encoder.encode(result, stamp)
            # the walking estimate first: gait_node pairs it with the main one by stamp
            if self.walk_pub is not None:
                same = walking is None or walking is result
                self.walk_pub.publish(data if same else self.encoder.encode(walking, stamp))
            self.pub.publish(data)
            for point in result.points if self.point_pubs else ():
                pub = self.point_pubs[point.name]
                if pub.get_subscription_count():  # nobody listening: skip encoding and writing
                    pub.publish(encode_point_stamped(stamp, point.point))
            self.count += 1
            if (
                self.marker_pub is not None
                and self.count % self.markers_every == 0
                and self.marker_pub.get_subscription_count()  # ≈ 0.5 ms to build: only if seen
            ):
                self.marker_pub.publish(to_ros(MarkerArray, balance_markers_msg(result, stamp)))

    def _invalid(point: Any) -> Any:
        from balance_estimators.status import Status

        return type(point)(point.name, point.point, False, False, Status.INVALID_INPUT)

    return EstimatorNode()


def main() -> int:
    """Console-script entry point (``ros2 run balance_estimation estimator_node``)."""
    require_ros(EXE)
    return run_node(EXE, make_node, executor=make_events_executor)


if __name__ == "__main__":
    sys.exit(main())

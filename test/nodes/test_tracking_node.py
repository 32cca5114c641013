"""tracking_node over real DDS: its commands are WholeBodyTracker's, NaN never leaves it, and
unreachable targets are clamped inside the joint limits and flagged on /diagnostics."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import FootContacts, GaitTargets  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from gait_ticks import diag_values, publish_state, push_recovery_ticks  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_util import peer_process, wait_for  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from balance_estimators.bags.convert import gait_targets_msg  # noqa: E402
from balance_estimators.nodes.rosmsg import to_ros  # noqa: E402
from balance_estimators.robot import load_robot  # noqa: E402
from sim_bridge.sim import resolve_model  # noqa: E402

pytestmark = pytest.mark.dds
ROOT = Path(__file__).resolve().parents[2]
NODE = ROOT / "balance_estimators" / "nodes" / "tracking_node.py"
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
TICK = 5_000_000  # ns, the IK's dt in config/tracking.yaml


@pytest.fixture(scope="module", params=["ik", "qp"])
def ros(request):  # type: ignore[no-untyped-def]
    """The node with each controller (IK + feed-forward, momentum QP torques)."""
    ticks = push_recovery_ticks()
    controller = request.param
    args = ("--ros-args", "-p", f"controller:={controller}")
    with peer_process(NODE, *args, ready=" up", timeout=60):
        rclpy.init()
        node = rclpy.create_node("test_tracking_node")
        got: dict[str, list] = {"commands": [], "diag": []}
        node.create_subscription(JointState, "/joint_commands", got["commands"].append, QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
        pubs = {
            "joints": node.create_publisher(JointState, "/joint_states", QOS),
            "odom": node.create_publisher(Odometry, "/base_odom", QOS),
            "contacts": node.create_publisher(FootContacts, "/foot_contacts", QOS),
            "targets": node.create_publisher(GaitTargets, "/gait/targets", QOS),
        }
        spin = lambda: rclpy.spin_once(node, timeout_sec=0.01)  # noqa: E731
        assert wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), spin, 30
        )
        assert wait_for(lambda: node.count_publishers("/joint_commands") > 0, spin, 30)
        yield node, pubs, got, spin, ticks, controller
        node.destroy_node()
        rclpy.shutdown()


def _send(pubs, state, targets_msg, stamp: int) -> None:  # type: ignore[no-untyped-def]
    publish_state(pubs, state, stamp)
    pubs["targets"].publish(targets_msg)


def _finite(msg: JointState) -> bool:
    return all(math.isfinite(x) for x in [*msg.position, *msg.velocity, *msg.effort])


def _reference_commands(ticks, controller: str) -> list:  # type: ignore[no-untyped-def]
    """WholeBodyTracker (config/tracking.yaml) run over exactly the messages the node gets,
    decoded by the node's own `inputs` functions: the commands the node must publish."""
    from balance_msgs.msg import FootContacts, GaitTargets
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from balance_estimators.bags.convert import (
        foot_contacts_msg,
        joint_state_msg,
        odometry_msg,
    )
    from balance_estimators.control.whole_body_ik import IkParameters
    from balance_estimators.gait.state_machine import FootGeometry
    from balance_estimators.gait.tracking import WholeBodyTracker
    from balance_estimators.nodes import inputs
    from balance_estimators.support_polygon import sole_points_from_mjcf

    path = resolve_model("biped")
    robot = load_robot(path)
    feet = ("left_foot", "right_foot")
    geometry = [FootGeometry(np.asarray(sole_points_from_mjcf(path, b), dtype=float)) for b in feet]
    tracker = WholeBodyTracker(
        robot,
        *geometry,
        IkParameters.from_yaml(ROOT / "config" / "tracking.yaml"),
        controller=controller,
    )
    out = []
    for tick in ticks:
        targets = inputs.gait_targets(
            to_ros(GaitTargets, gait_targets_msg(tick.targets, tick.stamp)), tick.stamp * 1e-9
        )
        state = inputs.robot_state(
            robot,
            to_ros(JointState, joint_state_msg(tick.state.joints, tick.stamp)),
            to_ros(Odometry, odometry_msg(tick.state.base, tick.stamp)),
        )
        contacts, _ = inputs.contact_samples(
            to_ros(FootContacts, foot_contacts_msg(tick.state.contacts, tick.stamp)), feet
        )
        left, right = tracker.measure_feet(state.q, contacts)
        out.append(tracker.track(state.q, targets, left, right, state.v))
    return out


def test_commands_match_the_tracker(ros) -> None:  # type: ignore[no-untyped-def]
    """Over a push-recovery step, every command equals WholeBodyTracker.track of the targets
    and state the node received (positions, velocities, efforts to 1e-9; QP 1e-7), in model joint
    order, and follows the library's in-process command (BalanceController) closely.

    The exact reference is the tracker run over the same messages: the IK integrates its
    joint reference, so the 1e-16 rounding of the quaternions and frame changes on the way
    through /base_odom and /gait/targets grows tick by tick through its damped
    pseudo-inverses (measured against the in-process command: 4.6e-9 rad/s at 0.86 s,
    1.0e-8 rad/s at 0.955 s)."""
    _, pubs, got, spin, ticks, controller = ros
    got["commands"].clear()
    for tick in ticks:
        _send(
            pubs,
            tick.state,
            to_ros(GaitTargets, gait_targets_msg(tick.targets, tick.stamp)),
            tick.stamp,
        )
        spin()
    assert wait_for(lambda: len(got["commands"]) >= len(ticks), spin, 30), len(got["commands"])
    assert len(got["commands"]) == len(ticks)
    expected = _reference_commands(ticks, controller)
    # The QP is solved iteratively (ProxQP to eps_abs = 1e-9 on its KKT residuals, warm
    # started): the messages' rounding moves where the iterations stop (measured over runs:
    # 0 to 2.0e-9 N·m, at eps_abs 1e-6 up to 2.4e-6 N·m), so its commands agree to 1e-7.
    atol = 1e-9 if controller == "ik" else 1e-7
    for tick, msg, ref in zip(ticks, got["commands"], expected, strict=True):
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == tick.stamp
        assert tuple(msg.name) == ref.joint_names
        for field, want in (
            ("position", ref.positions),
            ("velocity", ref.velocities),
            ("effort", ref.efforts),
        ):
            have = np.asarray(getattr(msg, field))
            assert np.allclose(have, want, rtol=0.0, atol=atol), (
                field,
                tick.stamp,
                float(np.max(np.abs(have - want))),
            )
        # ... and the in-process command the ticks were recorded with (BalanceController's
        # default controller, the QP), up to the rounding described above
        if controller == "qp":
            assert np.allclose(msg.position, tick.command.positions, atol=1e-6), tick.stamp
    # worth comparing: the stream has a swing (feet targets move) and non-zero feed-forward
    assert {t.targets.state_name for t in ticks} >= {"Lift", "Swing", "Drop"}
    assert max(np.abs(t.command.efforts).max() for t in ticks) > 1.0


def test_nan_never_leaves_the_node(ros) -> None:  # type: ignore[no-untyped-def]
    """NaN/inf in targets, joint states or contacts: every published command is finite (the
    last good one held), and each case is counted on /diagnostics."""
    _, pubs, got, spin, ticks, _ = ros
    base = 100_000_000_000
    tick = ticks[0]
    good = gait_targets_msg(tick.targets, base)

    def targets(k: int, **changes: object) -> GaitTargets:
        msg = to_ros(GaitTargets, gait_targets_msg(tick.targets, base + k * TICK))
        for path, value in changes.items():
            obj = msg
            *parents, leaf = path.split("__")
            for name in parents:
                obj = getattr(obj, name)
            setattr(obj, leaf, value)
        return msg

    got["commands"].clear()
    _send(pubs, tick.state, to_ros(GaitTargets, good), base)
    assert wait_for(lambda: len(got["commands"]) == 1, spin, 10)
    first = got["commands"][0]
    bad_targets = [
        targets(1, com_position__x=math.nan),
        targets(2, left_foot__orientation__w=math.inf),
        targets(3, right_foot_velocity__angular__z=math.nan),
        targets(4, state="Hop"),
        targets(5, stance_foot=1, swing_foot=1),  # the left foot both stance and swing
    ]
    for k, msg in enumerate(bad_targets, start=1):
        _send(pubs, tick.state, msg, base + k * TICK)
    # a NaN joint state and a NaN COP under good targets
    from balance_estimators.bags.convert import foot_contacts_msg, joint_state_msg, odometry_msg

    stamp = base + 6 * TICK
    js = to_ros(JointState, joint_state_msg(tick.state.joints, stamp))
    js.position = [math.nan, *list(js.position)[1:]]
    pubs["odom"].publish(to_ros(Odometry, odometry_msg(tick.state.base, stamp)))
    pubs["contacts"].publish(to_ros(FootContacts, foot_contacts_msg(tick.state.contacts, stamp)))
    pubs["joints"].publish(js)
    pubs["targets"].publish(targets(6))
    stamp = base + 7 * TICK
    fc = to_ros(FootContacts, foot_contacts_msg(tick.state.contacts, stamp))
    fc.feet[0].cop.x = math.nan
    pubs["odom"].publish(to_ros(Odometry, odometry_msg(tick.state.base, stamp)))
    pubs["contacts"].publish(fc)
    pubs["joints"].publish(to_ros(JointState, joint_state_msg(tick.state.joints, stamp)))
    pubs["targets"].publish(targets(7))
    assert wait_for(lambda: len(got["commands"]) >= 8, spin, 10), len(got["commands"])
    time.sleep(0.1)
    spin()
    assert len(got["commands"]) == 8, "one command per targets message, bad ones held"
    assert all(_finite(m) for m in got["commands"])
    for held in got["commands"][1:]:  # the last good command, servos held still
        assert list(held.position) == list(first.position)
        assert list(held.effort) == list(first.effort)
        assert not any(held.velocity)

    def counted() -> bool:
        v = diag_values(got["diag"][-1]) if got["diag"] else {}
        return int(v.get("bad_targets", 0)) >= 5 and int(v.get("bad_state", 0)) >= 2

    got["diag"].clear()
    assert wait_for(counted, spin, 5)


def test_unreachable_targets_stay_inside_the_joint_limits(ros) -> None:  # type: ignore[no-untyped-def]
    """Feet targets 1 m away and the COM 0.5 m down: the IK clamps, /diagnostics flags it
    infeasible, and no commanded position ever leaves the model's joint limits."""
    _, pubs, got, spin, ticks, _ = ros
    base = 200_000_000_000
    tick = ticks[0]
    robot = load_robot(resolve_model("biped"))
    idx = [j.idx_q for j in robot.joints]
    lower = np.asarray(robot.model.lowerPositionLimit)[idx]
    upper = np.asarray(robot.model.upperPositionLimit)[idx]
    got["commands"].clear()
    n = 60
    for k in range(n):
        msg = to_ros(GaitTargets, gait_targets_msg(tick.targets, base + k * TICK))
        msg.left_foot.position.x += 1.0
        msg.left_foot.position.z += 0.6
        msg.right_foot.position.y -= 1.0
        msg.com_position.z -= 0.5
        _send(pubs, tick.state, msg, base + k * TICK)
        spin()
    assert wait_for(lambda: len(got["commands"]) >= n, spin, 20), len(got["commands"])
    positions = np.array([m.position for m in got["commands"]])
    assert np.all(positions >= lower) and np.all(positions <= upper)
    # the request was clamped: a joint at its limit or held within reach of the measured one
    clamps = ("ik_joint_limit", "ik_deviation_limit")

    def flagged() -> bool:
        v = diag_values(got["diag"][-1]) if got["diag"] else {}
        clamped = any(int(v.get(k, 0)) >= 1 for k in clamps)
        return int(v.get("ik_infeasible", 0)) >= 1 and clamped and "INFEASIBLE" in v["ik_status"]

    got["diag"].clear()
    assert wait_for(flagged, spin, 5), diag_values(got["diag"][-1]) if got["diag"] else None
    status = next(st for st in got["diag"][-1].status if st.hardware_id == "tracking_node")
    assert status.level == status.WARN

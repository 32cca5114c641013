"""gait_node over real DDS: it answers estimates as the library's state machine does, holds
Stand when the estimates stop, and drops malformed input."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import BalanceEstimate, FootContacts, GaitTargets  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from gait_ticks import diag_values, publish_state, push_recovery_ticks  # noqa: E402
from geometry_msgs.msg import Twist  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_util import peer_process, wait_for  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from balance_estimators.bags.convert import balance_estimate_msg  # noqa: E402
from balance_estimators.nodes.rosmsg import to_ros  # noqa: E402

pytestmark = pytest.mark.dds
ROOT = Path(__file__).resolve().parents[2]
NODE = ROOT / "balance_estimators" / "nodes" / "gait_node.py"
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
TICK = 5_000_000  # ns between control ticks


@pytest.fixture(scope="module")
def ros():  # type: ignore[no-untyped-def]
    ticks = push_recovery_ticks()  # before the node starts: no DDS traffic while computing
    with peer_process(NODE, ready=" up", timeout=60):
        rclpy.init()
        node = rclpy.create_node("test_gait_node")
        got: dict[str, list] = {"targets": [], "diag": []}
        node.create_subscription(GaitTargets, "/gait/targets", got["targets"].append, QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
        pubs = {
            "joints": node.create_publisher(JointState, "/joint_states", QOS),
            "odom": node.create_publisher(Odometry, "/base_odom", QOS),
            "contacts": node.create_publisher(FootContacts, "/foot_contacts", QOS),
            "estimate": node.create_publisher(BalanceEstimate, "/balance/estimate", QOS),
            "walking": node.create_publisher(BalanceEstimate, "/balance/estimate_walking", QOS),
            "cmd_vel": node.create_publisher(Twist, "/cmd_vel", 10),
        }
        spin = lambda: rclpy.spin_once(node, timeout_sec=0.01)  # noqa: E731
        assert wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), spin, 30
        )
        assert wait_for(lambda: node.count_publishers("/gait/targets") > 0, spin, 30)
        yield node, pubs, got, spin, ticks
        node.destroy_node()
        rclpy.shutdown()


def _estimate(est, stamp: int) -> BalanceEstimate:  # type: ignore[no-untyped-def]
    return to_ros(BalanceEstimate, balance_estimate_msg(est, stamp))


def _send(pubs, tick, stamp: int, estimate: bool = True) -> None:  # type: ignore[no-untyped-def]
    publish_state(pubs, tick.state, stamp)
    if estimate:
        pubs["estimate"].publish(_estimate(tick.estimate, stamp))


def _xyz(v) -> list[float]:  # type: ignore[no-untyped-def]
    return [v.x, v.y, v.z]


def test_targets_match_the_library(ros) -> None:  # type: ignore[no-untyped-def]
    """A push-recovery stream of states + estimates gives, tick by tick, the library state
    machine's state, stance and swing foot, feet and COM targets (1e-9) and reference point."""
    _, pubs, got, spin, ticks = ros
    got["targets"].clear()
    for tick in ticks:
        _send(pubs, tick, tick.stamp)
        spin()
    assert wait_for(lambda: len(got["targets"]) >= len(ticks), spin, 30), len(got["targets"])
    assert len(got["targets"]) == len(ticks)
    seen = []
    for tick, msg in zip(ticks, got["targets"], strict=True):
        ref = tick.targets
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == tick.stamp
        assert (msg.state, msg.stance_foot, msg.swing_foot) == (
            ref.state_name,
            int(ref.stance_foot),
            int(ref.swing_foot),
        ), tick.stamp
        for foot, pose in (("left_foot", ref.left_foot), ("right_foot", ref.right_foot)):
            p = getattr(msg, foot)
            assert np.allclose(_xyz(p.position), pose.position, atol=1e-9), (foot, tick.stamp)
            q = [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
            assert abs(abs(np.dot(q, pose.quaternion_xyzw)) - 1.0) < 1e-9
            v = getattr(msg, f"{foot}_velocity")
            assert np.allclose(_xyz(v.linear), pose.linear_velocity, atol=1e-9)
        assert np.allclose(_xyz(msg.com_position), ref.com_position, atol=1e-9)
        assert np.allclose(_xyz(msg.com_velocity), ref.com_velocity, atol=1e-9)
        assert np.allclose(_xyz(msg.reference_point), ref.reference_point, atol=1e-9)
        assert np.allclose(_xyz(msg.tracking_point), ref.tracking_point, atol=1e-9)
        assert msg.reference_estimator == "sfpe"
        if not seen or seen[-1] != msg.state:
            seen.append(msg.state)
    # the stream is worth comparing: the push makes the library take a full recovery step
    # (how many steps the physics takes after it is the gait's business, not the node's)
    i = seen.index("Push")
    assert seen[:1] == ["Stand"] and seen[i : i + 5] == ["Push", "Lift", "Swing", "Drop", "Settle"]
    # /diagnostics reports how far from its Drop target the recovery step landed
    got["diag"].clear()
    assert wait_for(lambda: len(got["diag"]) > 0, spin, 5)
    values = diag_values(got["diag"][-1])
    assert 0.0 <= float(values["last_landing_error_m"]) < 0.05, values
    assert values["median_landing_error_m"] == values["last_landing_error_m"]  # one step
    assert abs(float(values["heading_rad"])) < 0.01  # no yaw rate commanded: as at reset


def test_no_estimate_holds_stand_and_warns(ros) -> None:  # type: ignore[no-untyped-def]
    """In a step, estimates stop while robot states keep coming: after estimate_timeout (0.2 s
    of stamp time) every tick is Stand, /diagnostics says "estimate timeout"; estimates back →
    status ok."""
    _, pubs, got, spin, ticks = ros
    base = 100_000_000_000
    got["targets"].clear()
    # the robot stands still; an SFPE 0.3 m ahead of it asks for a step (Stand → Push …)
    tick = ticks[-1]
    stepping = None
    for i in range(40):
        est = _estimate(tick.estimate, base + i * TICK)
        est.sfpe.point.x += 0.3
        est.sfpe.valid = est.sfpe.step_needed = True
        publish_state(pubs, tick.state, base + i * TICK)
        pubs["estimate"].publish(est)
        assert wait_for(lambda i=i: len(got["targets"]) > i, spin, 10)
        if got["targets"][-1].state not in ("Stand", "Lean"):
            stepping = i
            break
    assert stepping is not None, "an SFPE far outside the feet should start a step"
    last_estimate = base + stepping * TICK
    got["targets"].clear()
    n_quiet = 80  # 0.4 s of robot states without estimates
    for k in range(1, n_quiet + 1):
        publish_state(pubs, tick.state, last_estimate + k * TICK)
        spin()
    timed_out = (n_quiet * TICK - 200_000_000) // TICK  # ticks past the timeout
    assert wait_for(lambda: len(got["targets"]) >= timed_out, spin, 10), len(got["targets"])
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got["targets"]]
    assert min(stamps) - last_estimate > 200_000_000, "no tick before the timeout"
    assert {m.state for m in got["targets"]} == {"Stand"}
    assert all(m.stance_foot == 0 and m.swing_foot == 0 for m in got["targets"])
    got["diag"].clear()
    assert wait_for(lambda: len(got["diag"]) > 0, spin, 5)
    values = diag_values(got["diag"][-1])
    assert values["status"] == "estimate timeout" and int(values["estimate_timeout"]) >= 1

    # estimates return: the machine reports ok again
    got["targets"].clear()
    resume = last_estimate + (n_quiet + 1) * TICK
    for k in range(5):
        _send(pubs, ticks[-1], resume + k * TICK)
        spin()
    assert wait_for(lambda: len(got["targets"]) >= 5, spin, 10)
    got["diag"].clear()
    assert wait_for(lambda: len(got["diag"]) > 0, spin, 5)
    values = diag_values(got["diag"][-1])
    assert values["status"] == "ok" and values["realign_steps"] == "0"
    assert values["realign_timeouts"] == "0" and values["turn_steps"] == "0"


def test_landing_errors_on_diagnostics_are_the_last_and_the_median() -> None:
    """The last step's landing error and the median over the steps, m; steps without a known
    target (NaN) are skipped, none at all is "n/a"."""
    from balance_estimators.nodes.gait_node import landing_error_values

    assert landing_error_values([])["last_landing_error_m"] == "n/a"
    assert landing_error_values([np.full(2, np.nan)])["median_landing_error_m"] == "n/a"
    steps = [
        np.array([0.0, 0.01]),
        np.array([0.03, 0.04]),
        np.full(2, np.nan),
        np.array([0.0, 0.02]),
    ]
    assert landing_error_values(steps) == {
        "last_landing_error_m": "0.020",
        "median_landing_error_m": "0.020",
    }


def test_malformed_input_is_dropped_and_counted(ros) -> None:  # type: ignore[no-untyped-def]
    """NaN estimates are dropped (the tick still runs, targets finite), NaN joint states and
    cmd_vel are dropped, out-of-order estimates refused; all counted on /diagnostics."""
    _, pubs, got, spin, ticks = ros
    base = 200_000_000_000
    tick = ticks[0]
    got["targets"].clear()
    _send(pubs, tick, base)
    assert wait_for(lambda: len(got["targets"]) == 1, spin, 10)

    nan_est = _estimate(tick.estimate, base + TICK)
    nan_est.sfpe.point.x = math.nan
    nan_est.com.z = math.inf
    publish_state(pubs, tick.state, base + TICK)
    pubs["estimate"].publish(nan_est)
    assert wait_for(lambda: len(got["targets"]) == 2, spin, 10)
    m = got["targets"][-1]
    numbers = [*_xyz(m.com_position), *_xyz(m.reference_point), *_xyz(m.left_foot.position)]
    assert all(math.isfinite(x) for x in numbers)

    # a NaN joint state: the estimate at its stamp finds no usable robot state → dropped
    js = to_ros(JointState, {"name": list(tick.state.joints.names)})
    js.header.stamp.sec, js.header.stamp.nanosec = divmod(base + 2 * TICK, 10**9)
    js.position = [math.nan] * len(js.name)
    from balance_estimators.bags.convert import foot_contacts_msg, odometry_msg

    pubs["odom"].publish(to_ros(Odometry, odometry_msg(tick.state.base, base + 2 * TICK)))
    pubs["contacts"].publish(
        to_ros(FootContacts, foot_contacts_msg(tick.state.contacts, base + 2 * TICK))
    )
    pubs["joints"].publish(js)
    pubs["estimate"].publish(_estimate(tick.estimate, base + 2 * TICK))
    pubs["estimate"].publish(_estimate(tick.estimate, base))  # out of order
    bad = Twist()
    bad.linear.x = math.nan
    pubs["cmd_vel"].publish(bad)
    _send(pubs, tick, base + 3 * TICK)  # a good tick after all that
    assert wait_for(lambda: len(got["targets"]) == 3, spin, 10)
    time.sleep(0.2)
    spin()
    assert len(got["targets"]) == 3, "the NaN joint state gives no targets"

    def counted() -> bool:
        if not got["diag"]:
            return False
        v = diag_values(got["diag"][-1])
        keys = ("bad_estimate", "bad_joint_state", "out_of_order", "bad_cmd_vel")
        return all(int(v.get(k, "0")) >= 1 for k in keys)

    got["diag"].clear()
    assert wait_for(counted, spin, 5), diag_values(got["diag"][-1]) if got["diag"] else None

    # faster sideways than max_lateral_walk_speed: the lateral part is clipped, said, counted
    sideways = Twist()
    sideways.linear.y = 0.3
    pubs["cmd_vel"].publish(sideways)
    time.sleep(0.3)
    _send(pubs, tick, base + 4 * TICK)
    assert wait_for(lambda: len(got["targets"]) == 4, spin, 10)
    pubs["cmd_vel"].publish(Twist())  # the later tests run without a command
    time.sleep(0.3)
    got["diag"].clear()

    def clipped() -> bool:
        v = diag_values(got["diag"][-1]) if got["diag"] else {}
        return v.get("status") == "lateral cmd_vel clipped" and (
            int(v.get("lateral_cmd_vel_clipped", "0")) >= 1
        )

    assert wait_for(clipped, spin, 5), diag_values(got["diag"][-1]) if got["diag"] else None


def test_parameters_are_checked_by_the_library_and_applied_live(ros) -> None:  # type: ignore[no-untyped-def]
    """Set-parameters goes through GaitParameters: a negative gain or Drop/Swing thresholds
    that would chatter are refused with the library's reason; reference := icp takes effect
    on the next tick."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    node, pubs, got, spin, ticks = ros
    client = node.create_client(SetParameters, "/gait_node/set_parameters")
    assert wait_for(client.service_is_ready, spin, 10)

    def set_params(**values: object) -> list:  # type: ignore[type-arg]
        req = SetParameters.Request()
        for name, v in values.items():
            pv = (
                ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v))  # type: ignore[arg-type]
                if isinstance(v, float)
                else ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(v))
            )
            req.parameters.append(Parameter(name=name, value=pv))
        future = client.call_async(req)
        assert wait_for(future.done, spin, 10)
        return list(future.result().results)

    (neg,) = set_params(lean_gain=-1.0)
    assert not neg.successful and "lean_gain" in neg.reason
    (chatter,) = set_params(pushed_away_distance=0.01)
    assert not chatter.successful and "pushed_away_distance" in chatter.reason
    (bad_ref,) = set_params(reference="zmp")
    assert not bad_ref.successful and "sfpe" in bad_ref.reason
    (icp,) = set_params(reference="icp")
    assert icp.successful

    base = 300_000_000_000
    got["targets"].clear()
    _send(pubs, ticks[0], base)
    _send(pubs, ticks[0], base + TICK)
    assert wait_for(lambda: len(got["targets"]) >= 2, spin, 10)
    assert got["targets"][-1].reference_estimator == "icp"
    assert set_params(reference="sfpe")[0].successful


def test_while_walking_the_walking_estimate_is_stepped_onto(ros) -> None:  # type: ignore[no-untyped-def]
    """/balance/estimate_walking with the estimate's stamp (input.walking_estimate): its
    points are the reference while walking is commanded, /balance/estimate's while standing;
    one whose stamp differs is not used and is counted."""
    _, pubs, got, spin, ticks = ros
    base = 400_000_000_000
    tick = ticks[0]  # standing still

    def send(k: int, walking_offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
        stamp = base + k * TICK
        walking = _estimate(tick.estimate, stamp + walking_offset)
        for name in ("icp", "sfpe", "fpe3d"):
            getattr(walking, name).point.x += 0.2
        publish_state(pubs, tick.state, stamp)
        pubs["walking"].publish(walking)
        main = _estimate(tick.estimate, stamp)
        pubs["estimate"].publish(main)
        assert wait_for(lambda: bool(got["targets"]) and _stamp(got["targets"][-1]) == stamp,
                        spin, 10)  # fmt: skip
        msg = got["targets"][-1]
        point = lambda e: _xyz(getattr(e, msg.reference_estimator).point)  # noqa: E731
        return np.array(_xyz(msg.reference_point)), np.array([point(main), point(walking)])

    got["targets"].clear()
    for k in range(20):  # standing: /balance/estimate
        ref, (main, walking) = send(k)
    assert np.linalg.norm(ref[:2] - main[:2]) < 0.01, (ref, main)
    forward = Twist()
    forward.linear.x = 0.2
    pubs["cmd_vel"].publish(forward)
    time.sleep(0.3)
    for k in range(20, 45):  # walking commanded: /balance/estimate_walking
        ref, (main, walking) = send(k)
    assert np.linalg.norm(ref[:2] - walking[:2]) < 0.01, (ref, walking)
    got["diag"].clear()
    for k in range(45, 70):  # the walking estimate 1 ms off the estimate's stamp: not used
        ref, (main, walking) = send(k, walking_offset=1_000_000)
    assert np.linalg.norm(ref[:2] - main[:2]) < 0.01, (ref, main)
    pubs["cmd_vel"].publish(Twist())
    time.sleep(0.3)

    def counted() -> bool:
        v = diag_values(got["diag"][-1]) if got["diag"] else {}
        return int(v.get("no_walking_estimate", "0")) >= 25

    assert wait_for(counted, spin, 5), diag_values(got["diag"][-1]) if got["diag"] else None


def _stamp(msg) -> int:  # type: ignore[no-untyped-def]
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_estimates_without_a_valid_point_hold_stand_counted_and_warned(ros) -> None:  # type: ignore[no-untyped-def]
    """Estimates keep coming but every point is invalid (an estimator without odometry or
    contacts): past estimate_timeout the machine holds Stand, and each such tick is counted
    (no_valid_estimate) on /diagnostics at level WARN; valid points again → status ok and the
    count stops."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from balance_estimators.nodes.inputs import POINTS

    _, pubs, got, spin, ticks = ros
    base = 500_000_000_000
    tick = ticks[0]  # standing still

    def send(stamp: int, valid: bool) -> None:
        # with the walking estimate of the same stamp, as the estimator publishes them (the
        # node would otherwise hold the newest estimate back, waiting for one)
        est = _estimate(tick.estimate, stamp)
        for name in POINTS:
            getattr(est, name).valid = getattr(est, name).valid and valid
        publish_state(pubs, tick.state, stamp)
        pubs["walking"].publish(est)
        pubs["estimate"].publish(est)
        spin()

    got["targets"].clear()
    for k in range(5):
        send(base + k * TICK, valid=True)
    n_invalid = 80  # 0.4 s of estimates without a valid point
    for k in range(5, 5 + n_invalid):
        send(base + k * TICK, valid=False)
    assert wait_for(lambda: len(got["targets"]) >= 5 + n_invalid, spin, 20), len(got["targets"])
    past_timeout = [m for m in got["targets"] if _stamp(m) - (base + 4 * TICK) > 200_000_000]
    assert len(past_timeout) >= 35 and {m.state for m in past_timeout} == {"Stand"}

    def counted(at_least: int) -> bool:
        if not got["diag"]:
            return False
        v = diag_values(got["diag"][-1])
        return int(v.get("no_valid_estimate", "0")) >= at_least

    got["diag"].clear()
    assert wait_for(lambda: counted(35), spin, 5), (
        diag_values(got["diag"][-1]) if got["diag"] else None
    )
    (status,) = got["diag"][-1].status
    assert status.level == DiagnosticStatus.WARN
    values = diag_values(got["diag"][-1])
    assert values["status"] == "estimate timeout"
    seen = int(values["no_valid_estimate"])

    resume = base + (5 + n_invalid) * TICK
    got["targets"].clear()
    for k in range(5):
        send(resume + k * TICK, valid=True)
    assert wait_for(lambda: len(got["targets"]) >= 5, spin, 10)
    got["diag"].clear()
    assert wait_for(lambda: len(got["diag"]) > 0, spin, 5)
    values = diag_values(got["diag"][-1])
    assert values["status"] == "ok" and int(values["no_valid_estimate"]) == seen

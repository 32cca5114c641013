"""estimator_node over real DDS: it reproduces the library's estimate and survives bad input."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import BalanceEstimate, FootContacts  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_util import peer_process, wait_for  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from balance_estimators.bags.convert import foot_contacts_msg, joint_state_msg, odometry_msg  # noqa: E402
from balance_estimators.nodes.rosmsg import to_ros  # noqa: E402
from balance_estimators.robot import mujoco_to_pinocchio  # noqa: E402
from balance_estimators.suite import ESTIMATORS, estimator_from_yaml  # noqa: E402
from sim_bridge import Simulation  # noqa: E402

pytestmark = pytest.mark.dds
ROOT = Path(__file__).resolve().parents[2]
NODE = ROOT / "balance_estimators" / "nodes" / "estimator_node.py"
QOS = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope="module")
def ros():  # type: ignore[no-untyped-def]
    with peer_process(NODE, ready=" up"):
        rclpy.init()
        node = rclpy.create_node("test_estimator_node")
        got: dict[str, list] = {"estimate": [], "walking": [], "sfpe": [], "diag": []}
        node.create_subscription(BalanceEstimate, "/balance/estimate", got["estimate"].append, QOS)
        node.create_subscription(
            BalanceEstimate, "/balance/estimate_walking", got["walking"].append, QOS
        )
        node.create_subscription(PointStamped, "/balance/sfpe", got["sfpe"].append, QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
        pubs = {
            "js": node.create_publisher(JointState, "/joint_states", QOS),
            "odom": node.create_publisher(Odometry, "/base_odom", QOS),
            "fc": node.create_publisher(FootContacts, "/foot_contacts", QOS),
        }
        spin = lambda: rclpy.spin_once(node, timeout_sec=0.02)  # noqa: E731
        assert wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), spin, 30
        )
        yield node, pubs, got, spin
        node.destroy_node()
        rclpy.shutdown()


def _pushed_states(n: int = 40) -> list:
    """Sim states of the biped just after a push (moving, both feet down), one per 5 ms."""
    sim = Simulation("biped", keyframe="standing")
    sim.hold()
    sim.apply_push("pelvis", force_world=[120.0, 40.0, 0.0], duration=0.1)
    out = []
    for _ in range(n):
        sim.step(5)
        out.append((sim.state(), sim.data.qpos.copy(), sim.data.qvel.copy()))
    return out


def _publish(pubs, state, stamp: int, contacts: bool = True) -> None:  # type: ignore[no-untyped-def]
    pubs["odom"].publish(to_ros(Odometry, odometry_msg(state.base, stamp)))
    if contacts:
        pubs["fc"].publish(to_ros(FootContacts, foot_contacts_msg(state.contacts, stamp)))
    pubs["js"].publish(to_ros(JointState, joint_state_msg(state.joints, stamp)))


def test_estimates_match_the_library(ros) -> None:  # type: ignore[no-untyped-def]
    """Every point the node publishes equals the library's estimate of the same state (1e-9 m)."""
    _, pubs, got, spin = ros
    got["estimate"].clear()
    states = _pushed_states()
    est = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    for i, (s, _, _) in enumerate(states):
        _publish(pubs, s, stamp=1_000_000_000 + i * 5_000_000)
        time.sleep(0.002)  # odometry and contacts arrive before the joint state that triggers
        spin()
    assert wait_for(lambda: len(got["estimate"]) >= len(states), spin), len(got["estimate"])
    assert len(got["estimate"]) == len(states)
    steps = 0
    for (s, qpos, qvel), msg in zip(states, got["estimate"], strict=True):
        rs = mujoco_to_pinocchio(est.robot, qpos, qvel)  # ground truth, not the messages
        c = s.contacts
        ref = est.estimate(rs.q, rs.v, contacts=c.in_contact, cop=c.cop if c.any_contact else None)
        for name in ESTIMATORS:
            p, r = getattr(msg, name), getattr(ref, name)
            assert np.allclose([p.point.x, p.point.y, p.point.z], r.point, atol=1e-9), name
            assert (p.valid, p.step_needed, p.status) == (r.valid, r.step_needed, int(r.status))
            steps += p.step_needed
        assert msg.sfpe_energy == pytest.approx(ref.sfpe_energy, abs=1e-9)
    assert steps > 0, "the push should make at least one estimator ask for a step"
    assert wait_for(lambda: len(got["sfpe"]) >= len(states), spin)


def test_the_walking_estimate_has_the_walking_swing_leg_model(ros) -> None:  # type: ignore[no-untyped-def]
    """/balance/estimate_walking carries, at the same stamps, the library's estimate with
    momentum.walking_swing_leg (config/estimator.yaml: "lateral,sfpe=locked", a model per
    estimator): in single support its points differ from /balance/estimate's, in double
    support they are the same."""
    import yaml

    from balance_estimators.suite import WALKING_SWING_LEG

    _, pubs, got, spin = ros
    est = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    doc = yaml.safe_load((ROOT / "config" / "estimator.yaml").read_text())
    spec = doc["estimator_node"]["ros__parameters"]["momentum"]["walking_swing_leg"]
    assert spec == WALKING_SWING_LEG
    walk = est.with_swing_leg(spec)
    assert walk is not None
    states = _pushed_states(20)
    base = 2_000_000_000  # between the first test's stamps and the next one's
    got["estimate"].clear()
    got["walking"].clear()
    for i, (s, _, _) in enumerate(states):
        stamp = base + i * 5_000_000
        single = i % 2 == 0  # every other state: the left foot reported off the ground
        pubs["odom"].publish(to_ros(Odometry, odometry_msg(s.base, stamp)))
        fc = foot_contacts_msg(s.contacts, stamp)
        fc["feet"][0]["in_contact"] = not single
        pubs["fc"].publish(to_ros(FootContacts, fc))
        time.sleep(0.002)
        pubs["js"].publish(to_ros(JointState, joint_state_msg(s.joints, stamp)))
        spin()
    n = len(states)
    assert wait_for(lambda: len(got["walking"]) >= n and len(got["estimate"]) >= n, spin)
    differ = 0
    for i, ((s, qpos, qvel), main, walking) in enumerate(
        zip(states, got["estimate"], got["walking"], strict=True)
    ):
        assert walking.header.stamp == main.header.stamp
        rs = mujoco_to_pinocchio(est.robot, qpos, qvel)
        c = s.contacts
        contacts = (False, bool(c.in_contact[1])) if i % 2 == 0 else tuple(c.in_contact)
        cop = c.cops[1] if i % 2 == 0 else (c.cop if c.any_contact else None)
        own = est.estimate(rs.q, rs.v, contacts=contacts, cop=cop)
        ref = walk.reestimate(own, rs.q, rs.v, contacts, cop)
        for name in ESTIMATORS:
            p, r, m = getattr(walking, name), getattr(ref, name), getattr(main, name)
            assert np.allclose([p.point.x, p.point.y, p.point.z], r.point, atol=1e-9), (i, name)
            assert (p.valid, p.step_needed, p.status) == (r.valid, r.step_needed, int(r.status))
            gap = math.dist([p.point.x, p.point.y], [m.point.x, m.point.y])
            if i % 2:
                assert gap == 0.0, (i, name)  # double support: the same points
            differ += gap > 1e-6
    assert differ > 0, "the lifted leg's sideways momentum should move some point"


def test_bad_input_is_dropped_counted_and_survived(ros) -> None:  # type: ignore[no-untyped-def]
    """NaN, unknown joints, wrong lengths, out-of-order stamps, missing contacts: counted, node lives."""
    _, pubs, got, spin = ros
    s = _pushed_states(1)[0][0]
    t = 5_000_000_000
    _publish(pubs, s, t)
    time.sleep(0.05)

    def js(dt_ms: int) -> JointState:
        return to_ros(JointState, joint_state_msg(s.joints, t + dt_ms * 1_000_000))

    nan, unknown, short, good = js(1), js(2), js(3), js(4)
    nan.position = [math.nan] * len(nan.position)
    unknown.name = ["no_such_joint", *list(unknown.name)[1:]]
    short.position = list(short.position)[:-1]
    old = js(-1000)
    got["estimate"].clear()
    for m in (nan, unknown, short, old, good):
        pubs["js"].publish(m)
    time.sleep(0.05)
    _publish(pubs, s, t + 4_000_000)  # odometry and contacts at the good joint state's stamp
    assert wait_for(lambda: len(got["estimate"]) >= 1, spin)
    time.sleep(0.2)
    spin()
    assert len(got["estimate"]) == 1, "only the good joint state gives an estimate"
    good = got["estimate"][0]
    assert all(math.isfinite(getattr(good, n).point.x) for n in ESTIMATORS)

    got["diag"].clear()
    assert wait_for(
        lambda: any(_counts(d).get("bad_joint_state", 0) >= 3 for d in got["diag"]), spin, 5
    )
    counts = _counts(got["diag"][-1])
    assert counts["bad_joint_state"] >= 3 and counts["out_of_order"] >= 1


def _counts(diag) -> dict[str, int]:  # type: ignore[no-untyped-def]
    out = {}
    for st in diag.status:
        for kv in st.values:
            if kv.value.isdigit():
                out[kv.key] = int(kv.value)
    return out


def test_unreadable_bytes_are_counted_and_survived(ros) -> None:  # type: ignore[no-untyped-def]
    """Truncated and garbage CDR on all three inputs: counted as bad_message, then a good
    triple still gives an estimate (the node reads raw bytes with its own decoder)."""
    from rclpy.serialization import serialize_message

    _, pubs, got, spin = ros
    s = _pushed_states(1)[0][0]
    t = 8_000_000_000
    full = {
        "js": serialize_message(to_ros(JointState, joint_state_msg(s.joints, t))),
        "odom": serialize_message(to_ros(Odometry, odometry_msg(s.base, t))),
        "fc": serialize_message(to_ros(FootContacts, foot_contacts_msg(s.contacts, t))),
    }
    got["diag"].clear()
    for key, data in full.items():
        pubs[key].publish(data[: len(data) // 2])
        pubs[key].publish(b"\x00\x01\x00\x00" + bytes(range(7, 40)))
    assert wait_for(
        lambda: any(_counts(d).get("bad_message", 0) >= 6 for d in got["diag"]), spin, 5
    )
    got["estimate"].clear()
    _publish(pubs, s, t + 1_000_000)
    assert wait_for(lambda: len(got["estimate"]) >= 1, spin)
    assert got["estimate"][0].icp.valid


def test_a_joint_state_stamped_an_hour_ahead_stalls_nothing(ros) -> None:  # type: ignore[no-untyped-def]
    """One joint state stamped an hour ahead, then normal triples: each of those gives an
    estimate (the glitched one is dropped and counted as future_stamp); before, it waited
    at the head of the queue and every later joint state was "out of order"."""
    _, pubs, got, spin = ros
    s = _pushed_states(1)[0][0]
    t = 12_000_000_000
    _publish(pubs, s, t)
    assert wait_for(lambda: any(e.header.stamp.sec == 12 for e in got["estimate"]), spin)
    got["estimate"].clear()
    pubs["js"].publish(to_ros(JointState, joint_state_msg(s.joints, t + 3600 * 10**9)))
    time.sleep(0.05)
    for k in range(1, 6):
        _publish(pubs, s, t + k * 5_000_000)
    assert wait_for(lambda: len(got["estimate"]) >= 5, spin)
    stamps = [e.header.stamp.sec * 10**9 + e.header.stamp.nanosec for e in got["estimate"]]
    assert stamps == [t + k * 5_000_000 for k in range(1, 6)]
    got["diag"].clear()
    assert wait_for(
        lambda: any(_counts(d).get("future_stamp", 0) >= 1 for d in got["diag"]), spin, 5
    )


def test_non_finite_contacts_are_counted_not_used(ros) -> None:  # type: ignore[no-untyped-def]
    """A /foot_contacts with a NaN normal force of a foot in contact: counted bad_contacts,
    and with input.require_contacts (the default) the estimate is invalid, not computed from
    a garbled COP."""
    _, pubs, got, spin = ros
    s = _pushed_states(1)[0][0]
    t = 14_000_000_000
    fc = to_ros(FootContacts, foot_contacts_msg(s.contacts, t))
    assert fc.feet[0].in_contact
    fc.feet[0].wrench.force.z = math.nan
    got["estimate"].clear()
    pubs["odom"].publish(to_ros(Odometry, odometry_msg(s.base, t)))
    pubs["fc"].publish(fc)
    pubs["js"].publish(to_ros(JointState, joint_state_msg(s.joints, t)))
    assert wait_for(lambda: len(got["estimate"]) >= 1, spin)
    assert not any(getattr(got["estimate"][0], n).valid for n in ESTIMATORS)
    got["diag"].clear()
    assert wait_for(
        lambda: any(_counts(d).get("bad_contacts", 0) >= 1 for d in got["diag"]), spin, 5
    )


def test_markers_reach_a_subscriber(ros) -> None:  # type: ignore[no-untyped-def]
    """With a /balance/markers subscriber, a MarkerArray arrives every publish.markers_every
    (50) estimates, with the six points, the support polygon and COM/COG/COP markers."""
    from visualization_msgs.msg import MarkerArray

    node, pubs, _, spin = ros
    arrays: list = []
    sub = node.create_subscription(MarkerArray, "/balance/markers", arrays.append, 10)
    assert wait_for(lambda: node.count_publishers("/balance/markers") > 0, spin, 5)
    time.sleep(0.3)  # the node's writer discovers this reader
    states = _pushed_states(60)
    for i, (s, _, _) in enumerate(states):
        _publish(pubs, s, stamp=20_000_000_000 + i * 5_000_000)
        time.sleep(0.002)
        spin()
    assert wait_for(lambda: len(arrays) >= 1, spin, 10)
    names = {m.ns for m in arrays[0].markers}
    assert {"balance_points", "support_polygon"} <= names, names
    node.destroy_subscription(sub)

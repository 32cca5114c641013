"""balance_msgs over real DDS between two processes: messages, the service and the action."""

from __future__ import annotations

import copy
import random
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs import msg as bmsg  # noqa: E402
from balance_msgs.action import OptimizeDesign  # noqa: E402
from balance_msgs.srv import ApplyPush  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_util import fill, peer_process, wait_for  # noqa: E402

pytestmark = pytest.mark.dds
PEER = Path(__file__).resolve().parent.parent / "ros_peer.py"
TYPES = ["BalancePoint", "BalanceEstimate", "FootContact", "FootContacts", "GaitTargets"]


@pytest.fixture(scope="module")
def node():  # type: ignore[no-untyped-def]
    with peer_process(PEER):
        rclpy.init()
        n = rclpy.create_node("test_msgs_dds")
        yield n
        n.destroy_node()
        rclpy.shutdown()


def spin(node):  # type: ignore[no-untyped-def]
    return lambda: rclpy.spin_once(node, timeout_sec=0.05)


@pytest.mark.parametrize("name", TYPES)
def test_message_round_trip(node, name):  # type: ignore[no-untyped-def]
    """Every field of a randomly filled message survives publish → other process → publish back."""
    cls = getattr(bmsg, name)
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    received: list = []
    sub = node.create_subscription(cls, f"/roundtrip/out/{name}", received.append, qos)
    pub = node.create_publisher(cls, f"/roundtrip/in/{name}", qos)
    rng = random.Random(hash(name) & 0xFFFF)
    sent = [fill(cls(), rng) for _ in range(5)]
    assert wait_for(
        lambda: pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0, spin(node)
    )
    for m in sent:
        pub.publish(copy.deepcopy(m))
    assert wait_for(lambda: len(received) >= len(sent), spin(node)), (
        f"got {len(received)}/{len(sent)}"
    )
    assert received == sent
    node.destroy_subscription(sub)
    node.destroy_publisher(pub)


def test_apply_push_service_across_processes(node):  # type: ignore[no-untyped-def]
    """ApplyPush is served by another process: accepted pushes report |F|·T, bad ones a reason."""
    client = node.create_client(ApplyPush, "/peer/apply_push")
    assert client.wait_for_service(timeout_sec=10.0)
    req = ApplyPush.Request(body="torso", duration=0.1)
    req.force.x, req.force.y = 30.0, 40.0
    fut = client.call_async(req)
    assert wait_for(fut.done, spin(node))
    res = fut.result()
    assert res.accepted and res.impulse == pytest.approx(5.0) and "torso" in res.message
    fut = client.call_async(ApplyPush.Request(body="torso", duration=-1.0))
    assert wait_for(fut.done, spin(node))
    assert not fut.result().accepted and "duration" in fut.result().message


def test_optimize_design_action_across_processes(node):  # type: ignore[no-untyped-def]
    """The action streams one feedback per generation and returns its result; cancel is honoured."""
    client = ActionClient(node, OptimizeDesign, "/peer/optimize_design")
    assert client.wait_for_server(timeout_sec=10.0)
    feedback: list = []
    goal = OptimizeDesign.Goal(
        family="ip2", max_generations=4, population=10, lower=[0.0, 1.0], upper=[2.0, 3.0]
    )
    send = client.send_goal_async(goal, feedback_callback=lambda fb: feedback.append(fb.feedback))
    assert wait_for(send.done, spin(node))
    handle = send.result()
    assert handle.accepted
    res_fut = handle.get_result_async()
    assert wait_for(res_fut.done, spin(node))
    result = res_fut.result().result
    assert (
        result.success and list(result.best_parameters) == [1.0, 2.0] and result.evaluations == 40
    )
    assert [f.generation for f in feedback] == [0, 1, 2, 3]

    goal.max_generations = 200
    send = client.send_goal_async(goal)
    assert wait_for(send.done, spin(node))
    handle = send.result()
    cancel = handle.cancel_goal_async()
    assert wait_for(cancel.done, spin(node))
    res_fut = handle.get_result_async()
    assert wait_for(res_fut.done, spin(node))
    assert res_fut.result().result.canceled
    client.destroy()

"""A second process for cross-process DDS tests: echoes messages, serves a service and an action.

Run as ``python test/ros_peer.py``; prints "ready" once every entity exists, exits on SIGINT.
- every balance_msgs message type T: subscribes ``/roundtrip/in/T`` and republishes on
  ``/roundtrip/out/T``;
- ``/peer/apply_push`` (balance_msgs/srv/ApplyPush): accepted iff duration > 0, impulse =
  |force|·duration, message names the body;
- ``/peer/optimize_design`` (balance_msgs/action/OptimizeDesign): one feedback per generation
  (best objective 1/(g+1)), result best_parameters = (lower+upper)/2; honours cancel.
"""

from __future__ import annotations

import math
import sys
import time

import rclpy
from balance_msgs import msg as bmsg
from balance_msgs.action import OptimizeDesign
from balance_msgs.srv import ApplyPush
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

MESSAGE_TYPES = ["BalancePoint", "BalanceEstimate", "FootContact", "FootContacts", "GaitTargets"]
QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


class Peer(Node):
    def __init__(self) -> None:
        super().__init__("ros_peer")
        self._pubs = {}
        for name in MESSAGE_TYPES:
            cls = getattr(bmsg, name)
            self._pubs[name] = self.create_publisher(cls, f"/roundtrip/out/{name}", QOS)
            self.create_subscription(cls, f"/roundtrip/in/{name}", self._echo(name), QOS)
        self.create_service(ApplyPush, "/peer/apply_push", self._push)
        self._action = ActionServer(
            self,
            OptimizeDesign,
            "/peer/optimize_design",
            self._optimize,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
        )

    def _echo(self, name: str):  # type: ignore[no-untyped-def]
        return lambda m: self._pubs[name].publish(m)

    def _push(self, req: ApplyPush.Request, res: ApplyPush.Response) -> ApplyPush.Response:
        f = req.force
        res.accepted = req.duration > 0.0
        res.impulse = math.sqrt(f.x**2 + f.y**2 + f.z**2) * req.duration if res.accepted else 0.0
        res.message = f"push on {req.body}" if res.accepted else "duration must be > 0"
        return res

    def _optimize(self, goal):  # type: ignore[no-untyped-def]
        req = goal.request
        result = OptimizeDesign.Result()
        best = [(lo + hi) / 2 for lo, hi in zip(req.lower, req.upper, strict=True)]
        time.sleep(0.3)  # let the client's feedback subscription match before generation 0
        for g in range(req.max_generations):
            if goal.is_cancel_requested:
                goal.canceled()
                result.canceled = True
                result.best_parameters = best
                result.generations = g
                return result
            fb = OptimizeDesign.Feedback(
                generation=g, best_objective=1.0 / (g + 1), evaluations=(g + 1) * req.population
            )
            fb.best_parameters = best
            goal.publish_feedback(fb)
            time.sleep(0.05)
        goal.succeed()
        result.success = True
        result.best_parameters = best
        result.best_objective = 1.0 / req.max_generations
        result.generations = req.max_generations
        result.evaluations = req.max_generations * req.population
        return result


def main() -> int:
    rclpy.init()
    node = Peer()
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    print("ready", flush=True)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""ROS 2 node `tracking_node`: whole-body differential IK tracking /gait/targets into /joint_commands.

This executable currently comes up, declares and logs its parameters (defaults in
`config/tracking.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "tracking_node"
PARAMS = [
    ParamSpec(
        "robot_model",
        "robot description: bundled model name (biped, humanoid) or MJCF/URDF path",
        read_only=True,
    ),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation tracking_node`)."""
    return run_skeleton(
        "tracking_node",
        NODE_NAME,
        "tracking.yaml",
        PARAMS,
        "whole-body differential IK tracking /gait/targets into /joint_commands",
    )


if __name__ == "__main__":
    sys.exit(main())

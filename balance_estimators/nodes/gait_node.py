"""ROS 2 node `gait_node`: fall-catch-repeat gait state machine publishing /gait/targets.

This executable currently comes up, declares and logs its parameters (defaults in
`config/gait.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "gait_node"
PARAMS = [
    ParamSpec(
        "reference",
        "balance point the swing foot steps onto",
        choices=("sfpe", "fpe3d", "icp"),
    ),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation gait_node`)."""
    return run_skeleton(
        "gait_node",
        NODE_NAME,
        "gait.yaml",
        PARAMS,
        "fall-catch-repeat gait state machine publishing /gait/targets",
    )


if __name__ == "__main__":
    sys.exit(main())

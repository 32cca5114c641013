"""ROS 2 node `sim_bridge`: the MuJoCo simulation of a bundled biped over ROS 2.

This executable currently comes up, declares and logs its parameters (defaults in
`config/sim_bridge.yaml`) and spins; its full behaviour lands with the sim bridge issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "sim_bridge"
PARAMS = [
    ParamSpec("model", "bundled model name (biped, humanoid) or MJCF path", read_only=True),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation sim_bridge`)."""
    return run_skeleton(
        "sim_bridge",
        NODE_NAME,
        "sim_bridge.yaml",
        PARAMS,
        "MuJoCo physics, joint states, contacts, pushes, clock",
    )


if __name__ == "__main__":
    sys.exit(main())

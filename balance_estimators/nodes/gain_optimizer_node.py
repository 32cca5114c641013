"""ROS 2 node `gain_optimizer_node`: generalized gains service and design optimization action.

This executable currently comes up, declares and logs its parameters (defaults in
`config/gain_optimizer.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "gain_optimizer_node"
PARAMS = [
    ParamSpec("method", "default global optimizer", choices=("differential_evolution", "cma")),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation gain_optimizer_node`)."""
    return run_skeleton(
        "gain_optimizer_node",
        NODE_NAME,
        "gain_optimizer.yaml",
        PARAMS,
        "generalized gains service and design optimization action",
    )


if __name__ == "__main__":
    sys.exit(main())

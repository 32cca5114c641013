"""ROS 2 node `estimator_node`: balance points (ICP, DCM, FPE, 3D FPE, GFPE, SFPE) from /joint_states, /base_odom and /foot_contacts.

This executable currently comes up, declares and logs its parameters (defaults in
`config/estimator.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "estimator_node"
PARAMS = [
    ParamSpec(
        "robot_model",
        "robot description: bundled model name (biped, humanoid) or MJCF/URDF path",
        read_only=True,
    ),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation estimator_node`)."""
    return run_skeleton(
        "estimator_node",
        NODE_NAME,
        "estimator.yaml",
        PARAMS,
        "balance points (ICP, DCM, FPE, 3D FPE, GFPE, SFPE) from /joint_states, /base_odom and /foot_contacts",
    )


if __name__ == "__main__":
    sys.exit(main())

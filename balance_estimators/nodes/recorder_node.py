"""ROS 2 node `bag_recorder`: records the balance topics to an MCAP bag (rosbag2 layout).

This executable currently comes up, declares and logs its parameters (defaults in
`config/recorder.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "bag_recorder"
PARAMS = [
    ParamSpec("output_dir", "directory in which bag directories are created"),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation bag_recorder`)."""
    return run_skeleton(
        "bag_recorder",
        NODE_NAME,
        "recorder.yaml",
        PARAMS,
        "records the balance topics to an MCAP bag (rosbag2 layout)",
    )


if __name__ == "__main__":
    sys.exit(main())

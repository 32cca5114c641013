"""ROS 2 node `bag_replay`: replays an MCAP bag with its original timing and /clock.

This executable currently comes up, declares and logs its parameters (defaults in
`config/replay.yaml`) and spins; its full behaviour lands with its issue.
"""

from __future__ import annotations

import sys

from balance_estimators.nodes.common import ParamSpec
from balance_estimators.nodes.skeleton import run_skeleton

NODE_NAME = "bag_replay"
PARAMS = [
    ParamSpec("rate", "playback rate factor", min=0.01, max=100.0),
]


def main() -> int:
    """Console-script entry point (`ros2 run balance_estimation bag_replay`)."""
    return run_skeleton(
        "bag_replay",
        NODE_NAME,
        "replay.yaml",
        PARAMS,
        "replays an MCAP bag with its original timing and /clock",
    )


if __name__ == "__main__":
    sys.exit(main())

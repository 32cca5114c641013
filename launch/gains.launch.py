"""The gain optimizer node (design queries: ~/evaluate_gains, ~/optimize_design)."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description() -> LaunchDescription:
    config = Path(get_package_share_directory("balance_estimation")) / "config"
    return LaunchDescription(
        [
            Node(
                package="balance_estimation",
                executable="gain_optimizer_node",
                parameters=[str(config / "gain_optimizer.yaml")],
                output="screen",
            )
        ]
    )

"""The estimator alone, beside a real robot (or a bag replay) publishing its state.

ros2 launch balance_estimation estimator.launch.py robot_model:=/path/to/robot.urdf
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description() -> LaunchDescription:
    config = Path(get_package_share_directory("balance_estimation")) / "config"
    return LaunchDescription(
        [
            DeclareLaunchArgument("robot_model", default_value="biped"),
            DeclareLaunchArgument("use_sim_time", default_value="false"),
            Node(
                package="balance_estimation",
                executable="estimator_node",
                parameters=[
                    str(config / "estimator.yaml"),
                    {
                        "robot_model": LaunchConfiguration("robot_model"),
                        "use_sim_time": LaunchConfiguration("use_sim_time"),
                    },
                ],
                output="screen",
            ),
        ]
    )

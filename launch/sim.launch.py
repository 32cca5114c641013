"""Full closed loop on a full ROS 2 install: MuJoCo sim bridge, estimator, gait and tracking.

    ros2 launch balance_estimation sim.launch.py model:=biped record:=true

All nodes use sim time (/clock from the sim bridge) and their YAML defaults from
share/balance_estimation/config; the sim bridge publishes every 5 ms, the control period of
the tracking node's IK (see balance.launch.py for pacing and reference arguments).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description() -> LaunchDescription:
    config = Path(get_package_share_directory("balance_estimation")) / "config"
    sim_time = {"use_sim_time": True}
    model = LaunchConfiguration("model")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "model", default_value="biped", description="bundled robot model"
            ),
            DeclareLaunchArgument(
                "record", default_value="false", description="record an MCAP bag"
            ),
            Node(
                package="balance_estimation",
                executable="sim_bridge",
                # state every 5 ms: one /joint_commands per IK step (tracking.yaml dt = 0.005 s)
                parameters=[
                    str(config / "sim_bridge.yaml"),
                    sim_time,
                    {"model": model, "publish_every": 5},
                ],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="estimator_node",
                parameters=[str(config / "estimator.yaml"), sim_time, {"robot_model": model}],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="gait_node",
                parameters=[str(config / "gait.yaml"), sim_time, {"robot_model": model}],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="tracking_node",
                parameters=[str(config / "tracking.yaml"), sim_time, {"robot_model": model}],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="bag_recorder",
                # the bag's metadata names the model for balance-analyze
                parameters=[str(config / "recorder.yaml"), sim_time, {"robot_model": model}],
                condition=IfCondition(LaunchConfiguration("record")),
                output="screen",
            ),
        ]
    )

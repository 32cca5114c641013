"""The balance closed loop on a full ROS 2 install: sim bridge, estimator, gait and tracking.

    ros2 launch balance_estimation balance.launch.py                 # realtime, 200 Hz control
    ros2 launch balance_estimation balance.launch.py pacing:=lockstep
    ros2 service call /sim/step balance_msgs/srv/StepSim "{steps: 5}"   # lockstep: kick once

The same graph as ``scripts/ros_closed_loop.py`` (which the tests run): the sim bridge
publishes its state every ``publish_every`` = 5 physics steps (5 ms, the tracking node's IK
``dt`` in config/tracking.yaml, so one command per IK step); in lockstep each
``/joint_commands`` message advances it those 5 steps. The estimator uses the measured
angular momentum for the SFPE (as the gait's in-process runner does; the thesis's rigid-body
form is singular in single support, see the README). The other nodes run on sim time (/clock
from the sim bridge) with their YAML defaults from share/balance_estimation/config.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription

CONTROL_STEPS = 5  # physics steps per control tick = tracking.yaml dt / sim_bridge.yaml timestep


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
                "pacing",
                default_value="realtime",
                description="sim pacing: realtime | fast | lockstep",
            ),
            DeclareLaunchArgument(
                "reference",
                default_value="sfpe",
                description="stepping reference: sfpe | fpe3d | icp",
            ),
            DeclareLaunchArgument(
                "record", default_value="false", description="record an MCAP bag"
            ),
            Node(
                package="balance_estimation",
                executable="sim_bridge",
                parameters=[
                    str(config / "sim_bridge.yaml"),
                    {
                        "model": model,
                        "pacing": LaunchConfiguration("pacing"),
                        "publish_every": CONTROL_STEPS,
                        "lockstep_steps_per_command": CONTROL_STEPS,
                    },
                ],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="estimator_node",
                parameters=[
                    str(config / "estimator.yaml"),
                    sim_time,
                    {"robot_model": model, "sfpe.angular_momentum": "measured"},
                ],
                output="screen",
            ),
            Node(
                package="balance_estimation",
                executable="gait_node",
                parameters=[
                    str(config / "gait.yaml"),
                    sim_time,
                    {"robot_model": model, "reference": LaunchConfiguration("reference")},
                ],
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
                parameters=[str(config / "recorder.yaml"), sim_time, {"robot_model": model}],
                condition=IfCondition(LaunchConfiguration("record")),
                output="screen",
            ),
        ]
    )

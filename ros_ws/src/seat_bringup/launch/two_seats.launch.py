"""Two seats side by side (config/two_seats.yaml).

ros2 launch seat_bringup two_seats.launch.py [namespace:=/rig] [use_sim_time:=true]
    [params_file:=FILE]
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration

_PASSED = ("namespace", "use_sim_time", "params_file")


def generate_launch_description():
    share = get_package_share_directory("seat_bringup")
    arguments = {"suite": os.path.join(share, "config", "two_seats.yaml")}
    arguments.update({name: LaunchConfiguration(name) for name in _PASSED})
    return LaunchDescription(
        [
            *(DeclareLaunchArgument(name, default_value="") for name in _PASSED),
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(os.path.join(share, "launch", "suite.launch.py")),
                launch_arguments=arguments.items(),
            ),
        ]
    )

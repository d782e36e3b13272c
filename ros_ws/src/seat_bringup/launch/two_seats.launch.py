"""Two seats side by side (config/two_seats.yaml).

`ros2 launch seat_bringup two_seats.launch.py`
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource


def generate_launch_description():
    share = get_package_share_directory("seat_bringup")
    return LaunchDescription(
        [
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(os.path.join(share, "launch", "suite.launch.py")),
                launch_arguments={"suite": os.path.join(share, "config", "two_seats.yaml")}.items(),
            )
        ]
    )

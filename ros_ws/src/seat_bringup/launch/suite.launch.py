"""Start the seatvib suite from a suite YAML on a ROS 2 Jazzy install.

    ros2 launch seat_bringup suite.launch.py [suite:=FILE] [namespace:=/rig]
        [use_sim_time:=true] [params_file:=FILE]

The suite file is the one `bringup` reads (config/suite.yaml by default): a ROS 2 params
file plus the `seatvib_nodes` list (namespaces, remappings, parameter overrides).
namespace:= pushes every node under a namespace, use_sim_time:= sets it on every node,
params_file:= is given to every node after the suite's own parameters (so it wins).
"""

import os
import shutil
import tempfile

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnShutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from seat_bringup.suite import load_suite

_BOOLEANS = {"": None, "true": True, "false": False}


def _nodes(context):
    sim_time = LaunchConfiguration("use_sim_time").perform(context).strip().lower()
    if sim_time not in _BOOLEANS:
        raise ValueError(f"use_sim_time:={sim_time} is not true or false")
    suite = load_suite(LaunchConfiguration("suite").perform(context)).with_arguments(
        LaunchConfiguration("namespace").perform(context), _BOOLEANS[sim_time]
    )
    tmp = tempfile.mkdtemp(prefix="seatvib-launch-")
    params = os.path.join(tmp, "params.yaml")
    suite.write_params_file(params)
    files = [params] if suite.parameters else []
    extra = LaunchConfiguration("params_file").perform(context)
    if extra:
        files.append(extra)
    actions = [  # the params file lives as long as the launch
        RegisterEventHandler(
            OnShutdown(on_shutdown=lambda event, ctx: shutil.rmtree(tmp, ignore_errors=True))
        )
    ]
    for spec in suite.nodes:
        actions.append(
            Node(
                package=spec.package,
                executable=spec.executable,
                namespace=spec.namespace,
                name=spec.name,
                arguments=spec.arguments,
                parameters=[*files, spec.parameters],
                remappings=list(spec.remappings.items()),
                output="screen",
            )
        )
    return actions


def generate_launch_description():
    default = os.path.join(get_package_share_directory("seat_bringup"), "config", "suite.yaml")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "suite",
                default_value=default,
                description="suite YAML (params file + seatvib_nodes list)",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="namespace pushed onto every node"
            ),
            DeclareLaunchArgument(
                "use_sim_time",
                default_value="",
                description="true/false: set use_sim_time on every node ('' = as the suite)",
            ),
            DeclareLaunchArgument(
                "params_file",
                default_value="",
                description="ROS 2 params file given to every node after the suite's",
            ),
            OpaqueFunction(function=_nodes),
        ]
    )

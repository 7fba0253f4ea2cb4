"""Training on a ROS 2 install: the evolver and N simulators.

    ros2 launch eneat_ros train.launch.py simulators:=4 run_dir:=runs/walk \
        config:=$(ros2 pkg prefix eneat_ros)/share/eneat_ros/config/nc_eneat.yaml

Simulators on other hosts join by running `ros2 run eneat_ros simulator` on the same
ROS_DOMAIN_ID (see the README); `simulators:=0` starts the evolver alone.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context):
    config = LaunchConfiguration("config").perform(context)
    count = int(LaunchConfiguration("simulators").perform(context))
    evolver = Node(package="eneat_ros", executable="evolver", name="evolver", output="screen",
                   parameters=[config, {"run_dir": LaunchConfiguration("run_dir"),
                                        "resume": LaunchConfiguration("resume"),
                                        "min_simulators": max(1, count)}])
    simulators = [Node(package="eneat_ros", executable="simulator", name=f"simulator_{i}",
                       output="screen",
                       parameters=[{"simulator_id": f"{os.uname().nodename}-sim{i}",
                                    "slots": LaunchConfiguration("slots")}])
                  for i in range(count)]
    # The run ends when the evolver does (status 0 when the stopping condition is met).
    stop_all = RegisterEventHandler(OnProcessExit(target_action=evolver,
                                                  on_exit=[EmitEvent(event=Shutdown())]))
    return [evolver, *simulators, stop_all]


def generate_launch_description():
    share = get_package_share_directory("eneat_ros")
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=os.path.join(share, "config",
                                                                   "nc_eneat.yaml"),
                              description="preset (a ROS parameter file for the evolver)"),
        DeclareLaunchArgument("simulators", default_value="2", description="simulators here"),
        DeclareLaunchArgument("slots", default_value="64", description="slots per simulator"),
        DeclareLaunchArgument("run_dir", default_value="runs/ros", description="run directory"),
        DeclareLaunchArgument("resume", default_value="false", description="continue a run"),
        OpaqueFunction(function=_nodes),
    ])

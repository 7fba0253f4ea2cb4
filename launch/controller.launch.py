"""A champion driving a walker on a ROS 2 install.

    ros2 launch eneat_ros controller.launch.py champion_file:=runs/walk/champion.json
    ros2 launch eneat_ros controller.launch.py mode:=external   # your walker's topics

Topics (relative, so `namespace:=/walker1` moves them): walker/joint_states,
walker/odom, walker/command, and in external mode walker/observation in.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    args = [("champion_file", "", "champion.json (empty: follow eneat/champion only)"),
            ("follow_champion", "true", "swap to each new champion on eneat/champion"),
            ("mode", "sim", "'sim' (built-in Walker2d) or 'external'"),
            ("rate_hz", "0.0", "sim mode: control rate (0: real time)"),
            ("namespace", "", "namespace of the controller's topics")]
    return LaunchDescription([
        *[DeclareLaunchArgument(name, default_value=default, description=text)
          for name, default, text in args],
        Node(package="eneat_ros", executable="controller", name="controller", output="screen",
             namespace=LaunchConfiguration("namespace"),
             parameters=[{name: LaunchConfiguration(name) for name, _, _ in args[:4]}]),
    ])

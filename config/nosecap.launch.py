"""Launch the nosecap node (ROS 2 Jazzy).

    ros2 launch config/nosecap.launch.py
    ros2 launch config/nosecap.launch.py namespace:=srb_left time_scale:=0.0

The node is the `nosecap` binary of the `nosecap` package (colcon-ros-cargo installs it under
lib/nosecap). launch_ros passes it `--ros-args -r __node:=... -r __ns:=... --params-file ...`
and a trailing `--ros-args`, all of which the node reads as rcl does.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    here = os.path.dirname(os.path.abspath(__file__))
    params_file = os.path.join(here, "nosecap.params.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the node and its relative topics"),
        DeclareLaunchArgument("time_scale", default_value="1.0",
                              description="0 = as fast as possible, 1 = real time"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="follow /clock (ros2 bag play --clock)"),
        Node(
            package="nosecap",
            executable="nosecap",
            name="nosecap",
            namespace=LaunchConfiguration("namespace"),
            # `nosecap node` is the node; the ROS arguments follow.
            arguments=["node"],
            parameters=[
                params_file,
                {
                    "time_scale": LaunchConfiguration("time_scale"),
                    "use_sim_time": LaunchConfiguration("use_sim_time"),
                },
            ],
            # Examples of remapping onto an existing graph's names:
            # remappings=[("booster_state", "/srb/state"), ("separation_command", "/srb/baroswitch")],
            output="screen",
        ),
    ])

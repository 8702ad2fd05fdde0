"""Launch the nosecap node (ROS 2 Jazzy), and RViz with config/nosecap.rviz if asked.

    ros2 launch nosecap nosecap.launch.py                      # after colcon build
    ros2 launch nosecap nosecap.launch.py rviz:=true
    ros2 launch config/nosecap.launch.py namespace:=srb_left time_scale:=0.0

The node is the `nosecap` binary of the `nosecap` package (colcon-ros-cargo installs it under
lib/nosecap, and this directory, config/, under share/nosecap/config, where `ros2 launch` finds
this file). launch_ros passes it `--ros-args -r __node:=... -r __ns:=... --params-file ...`
and a trailing `--ros-args`, all of which the node reads as rcl does. The params file and the
RViz configuration are read from the directory this file is in, installed or not.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    here = os.path.dirname(os.path.abspath(__file__))
    params_file = os.path.join(here, "nosecap.params.yaml")
    rviz_config = os.path.join(here, "nosecap.rviz")
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the node and its relative topics"),
        DeclareLaunchArgument("time_scale", default_value="1.0",
                              description="0 = as fast as possible, 1 = real time"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="follow /clock (ros2 bag play --clock)"),
        DeclareLaunchArgument("rviz", default_value="false",
                              description="also start rviz2 with nosecap.rviz (fixed frame booster)"),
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
        Node(
            package="rviz2",
            executable="rviz2",
            name="rviz2",
            arguments=["-d", rviz_config],
            parameters=[{"use_sim_time": LaunchConfiguration("use_sim_time")}],
            condition=IfCondition(LaunchConfiguration("rviz")),
            output="screen",
        ),
    ])

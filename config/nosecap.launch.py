"""Launch the nosecap node (ROS 2 Jazzy), and RViz with config/nosecap.rviz if asked.

    ros2 launch nosecap nosecap.launch.py                      # after colcon build
    ros2 launch nosecap nosecap.launch.py rviz:=true
    ros2 launch config/nosecap.launch.py namespace:=srb_left time_scale:=0.0
    ros2 launch nosecap nosecap.launch.py managed:=true                 # lifecycle, autostarted
    ros2 launch nosecap nosecap.launch.py managed:=true autostart:=false  # left unconfigured

The node is the `nosecap` binary of the `nosecap` package (colcon-ros-cargo installs it under
lib/nosecap, and this directory, config/, under share/nosecap/config, where `ros2 launch` finds
this file). launch_ros passes it `--ros-args -r __node:=... -r __ns:=... --params-file ...`
and a trailing `--ros-args`, all of which the node reads as rcl does. The params file and the
RViz configuration are read from the directory this file is in, installed or not.

With managed:=true the node is a launch_ros LifecycleNode started with `-p managed:=true`
(it comes up `unconfigured`). With autostart:=true (the default) this file then walks it to
`active` as launch_ros's lifecycle example does: a ChangeState(configure) event, and on its
transition to `inactive` a ChangeState(activate). (Jazzy's LifecycleNode has no `autostart`
argument of its own.) With autostart:=false a lifecycle manager (nav2's, with bond_timeout 0.0)
or `ros2 lifecycle set /nosecap configure` brings it up.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.conditions import IfCondition
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition


def _is_true(value):
    return value.strip().lower() in ("true", "1", "yes", "on")


def _nosecap(context, params_file):
    """The node: plain, or (managed:=true) a LifecycleNode, autostarted unless autostart:=false."""
    managed = _is_true(LaunchConfiguration("managed").perform(context))
    autostart = _is_true(LaunchConfiguration("autostart").perform(context))
    overrides = {
        "time_scale": LaunchConfiguration("time_scale"),
        "use_sim_time": LaunchConfiguration("use_sim_time"),
    }
    if not managed:
        return [Node(
            package="nosecap",
            executable="nosecap",
            name="nosecap",
            namespace=LaunchConfiguration("namespace"),
            # `nosecap node` is the node; the ROS arguments follow.
            arguments=["node"],
            parameters=[params_file, overrides],
            # Examples of remapping onto an existing graph's names:
            # remappings=[("booster_state", "/srb/state"), ("separation_command", "/srb/baroswitch")],
            output="screen",
        )]
    node = LifecycleNode(
        package="nosecap",
        executable="nosecap",
        name="nosecap",
        namespace=LaunchConfiguration("namespace"),
        arguments=["node"],
        parameters=[params_file, dict(overrides, managed=True)],
        output="screen",
    )
    if not autostart:
        return [node]
    activate = RegisterEventHandler(OnStateTransition(
        target_lifecycle_node=node,
        goal_state="inactive",
        entities=[EmitEvent(event=ChangeState(
            lifecycle_node_matcher=matches_action(node),
            transition_id=Transition.TRANSITION_ACTIVATE,
        ))],
    ))
    configure = EmitEvent(event=ChangeState(
        lifecycle_node_matcher=matches_action(node),
        transition_id=Transition.TRANSITION_CONFIGURE,
    ))
    return [activate, node, configure]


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
        DeclareLaunchArgument("managed", default_value="false",
                              description="a managed (lifecycle) node, -p managed:=true"),
        DeclareLaunchArgument("autostart", default_value="true",
                              description="managed: configure and activate it at launch"),
        OpaqueFunction(function=_nosecap, args=[params_file]),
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

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nosecap</name>
  <version>0.1.0</version>
  <description>
    The NASA MSFC NOSECAP model of the Space Shuttle SRB nose-cap separation as a ROS 2 node
    (ros2-client / RustDDS, no rcl needed). Build with colcon-ros-cargo next to nosecap_msgs
    (msg/): in the workspace, `ln -s nosecap/msg src/nosecap_msgs` (colcon does not look inside
    a package for another), then
    `colcon build --packages-select nosecap_msgs nosecap --cargo-args --release`; config/ (the
    launch file, parameters, RViz and Foxglove layouts, vehicles, cases) is installed to
    share/nosecap/config (Cargo.toml, [package.metadata.ros] install_to_share).
  </description>
  <maintainer email="nosecap@example.invalid">nosecap maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>cargo</buildtool_depend>

  <!-- The message types, so that ros2 topic echo / ros2 bag know them. -->
  <exec_depend>nosecap_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Only for `ros2 launch nosecap nosecap.launch.py rviz:=true`. -->
  <exec_depend>rviz2</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>

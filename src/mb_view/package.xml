<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mb_view</name>
  <version>0.1.0</version>
  <description>Watching a running rig: the foxglove_view node (the rig's topics over the Foxglove WebSocket protocol, the instruments' samples unpacked for plotting, the rotor as 3-D markers), a Foxglove layout, and topic and node tools for installs without ros2cli.</description>
  <maintainer email="maintainers@mb-rig.dev">mb-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>mb_interfaces</exec_depend>
  <exec_depend>mb_rig_common</exec_depend>
  <exec_depend>mb_recording</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-websockets</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

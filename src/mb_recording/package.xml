<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mb_recording</name>
  <version>0.1.0</version>
  <description>Recording like rosbag2: an MCAP library (writer, reader, schema, CDR view) that needs no rclpy, and the recorder and replay nodes on top.</description>
  <maintainer email="maintainers@mb-rig.dev">mb-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>mb_interfaces</exec_depend>
  <exec_depend>mb_rig_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-nptdms-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

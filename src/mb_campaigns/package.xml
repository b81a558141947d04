<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mb_campaigns</name>
  <version>0.1.0</version>
  <description>The test procedures of the bench through the ROS graph: one module per procedure, the runner, the campaign API, the command line, the /run_procedure action server and the reports.</description>
  <maintainer email="maintainers@mb-rig.dev">mb-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>mb_interfaces</exec_depend>
  <exec_depend>mb_rig_common</exec_depend>
  <exec_depend>mb_sim</exec_depend>
  <exec_depend>mb_sensors</exec_depend>
  <exec_depend>mb_analysis</exec_depend>
  <exec_depend>mb_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-nptdms-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-pytest</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

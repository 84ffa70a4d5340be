<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>freefall_common</name>
  <version>0.1.0</version>
  <description>The freefall rig's vocabulary as data (gears, phases, lights, faults, flight-condition fields, monitor limits, modes, topic and service names), shared by every other package.</description>
  <maintainer email="freefall-rig@example.com">freefall rig team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- freefall_common.typestore: the rig's types for rosbags, from freefall_interfaces' installed files -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

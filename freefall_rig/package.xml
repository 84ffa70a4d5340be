<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>freefall_rig</name>
  <version>0.1.0</version>
  <description>Launch-free running of the freefall rig: private DDS domains, node processes, the Rig API for users' tests.</description>
  <maintainer email="freefall-rig@example.com">freefall rig team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>freefall_interfaces</exec_depend>
  <exec_depend>freefall_common</exec_depend>
  <exec_depend>freefall_sim</exec_depend>
  <exec_depend>freefall_monitor</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- The pytest plugin (freefall_rig.pytest_plugin) is part of the package, for users' own rig tests. -->
  <exec_depend>python3-pytest</exec_depend>
  <!-- Only rig.launch.py needs these; the package itself runs the nodes without a launch system. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

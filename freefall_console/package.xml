<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>freefall_console</name>
  <version>0.1.0</version>
  <description>Operator console of the freefall rig: a web page on 127.0.0.1 that shows the gear lights, cockpit messages, live signals and the verdict, and sends the handle, flight-condition, fault, reset and recording commands.</description>
  <maintainer email="freefall-rig@example.com">freefall rig team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>freefall_interfaces</exec_depend>
  <exec_depend>freefall_common</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-tornado</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

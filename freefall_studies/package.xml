<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>freefall_studies</name>
  <version>0.1.0</version>
  <description>Studies of the free-fall model without ROS: envelope sweeps (local processes or Dask) and restrictor optimisation, judged with the monitor's checks.</description>
  <maintainer email="freefall-rig@example.com">freefall rig team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>freefall_common</exec_depend>
  <exec_depend>freefall_sim</exec_depend>
  <exec_depend>freefall_monitor</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- dask[distributed] (the sweeps' cluster backend) has no rosdep key: setup/requirements.txt installs it
       from PyPI. -->

  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

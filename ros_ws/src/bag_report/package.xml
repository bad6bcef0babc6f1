<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bag_report</name>
  <version>0.1.0</version>
  <description>Self-contained HTML report of a recorded run (an MCAP bag): per drone and ground robot the time plots and metrics a reviewer wants, the graph's topics and rates, and the diagnostics warnings.</description>
  <maintainer email="maintainers@adaptive-nav.invalid">Adaptive navigation maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The top of the dependency graph: it reads what the other packages record. -->
  <exec_depend>robot_common</exec_depend>
  <exec_depend>altitude_control</exec_depend>
  <exec_depend>nav_fsm</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

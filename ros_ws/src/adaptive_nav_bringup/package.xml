<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>adaptive_nav_bringup</name>
  <version>0.1.0</version>
  <description>Launch files (ROS 2 YAML launch format) that bring up the simulated, emulated and real AR.Drone 2.0 and X80SV graphs and the altitude mission demo.</description>
  <maintainer email="maintainers@adaptive-nav.invalid">Adaptive navigation maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>robot_common</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>altitude_control</exec_depend>
  <exec_depend>ardrone_driver</exec_depend>
  <exec_depend>x80sv_driver</exec_depend>
  <exec_depend>nav_fsm</exec_depend>
  <exec_depend>mcap_bag</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

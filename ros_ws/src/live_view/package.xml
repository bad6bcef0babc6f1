<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>live_view</name>
  <version>0.1.0</version>
  <description>Live view: a Foxglove WebSocket bridge (foxglove_bridge) for every topic of the graph, with client publish, parameters, services, connection graph, sim time and package:// assets.</description>
  <maintainer email="maintainers@adaptive-nav.invalid">Adaptive navigation maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>robot_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <!-- the recorder's message-definition builder (ros2msg schema text) -->
  <exec_depend>mcap_bag</exec_depend>
  <exec_depend>python3-foxglove-sdk</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

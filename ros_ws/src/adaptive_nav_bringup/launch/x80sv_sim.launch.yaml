# Simulated X80SV (unicycle_sim_node with ray-cast IR/sonar in a world) driven by nav_fsm_node.
#   ros2 launch adaptive_nav_bringup x80sv_sim.launch.yaml world:=office_room
# Send a geometry_msgs/PoseStamped (frame odom) on <namespace>/<goal_topic> to drive to a goal.
launch:
- arg: {name: namespace, default: x80sv, description: "namespace of the robot's nodes and topics"}
- arg: {name: world, default: cluttered, description: "world file path or shipped quad_sim world name (empty: no obstacles)"}
- arg: {name: delay, default: "0.0", description: "actuator transport delay of the simulated robot [s]"}
- arg: {name: goal_topic, default: goal_pose, description: "topic nav_fsm_node takes goals from (/goal_pose: RViz's goal tool)"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_x80sv_sim)", description: "bag directory of the recorder (must not exist)"}
- let: {name: robot_config, value: "$(find-pkg-share robot_common)/config/x80sv.yaml"}
- group:
  - push-ros-namespace: {namespace: "$(var namespace)"}
  - node:
      pkg: quad_sim
      exec: unicycle_sim_node
      name: unicycle_sim
      output: screen
      param:
      - {from: "$(var robot_config)"}
      - {name: world, value: "$(var world)", type: str}
      - {name: actuator_delay, value: "$(var delay)", type: float}
  - node:
      pkg: nav_fsm
      exec: nav_fsm_node
      name: nav_fsm
      output: screen
      param:
      - {from: "$(var robot_config)"}
      remap:
      - {from: goal_pose, to: "$(var goal_topic)"}
- node: {pkg: mcap_bag, exec: record, args: "-a -o $(var bag)", output: screen, if: "$(var record)"}

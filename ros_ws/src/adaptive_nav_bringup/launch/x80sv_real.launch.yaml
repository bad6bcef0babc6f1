# A real Dr Robot X80SV: x80sv_driver_node on the robot's WiFi module (192.168.0.201:10001) and
# nav_fsm_node. Nothing else is started.
#   ros2 launch adaptive_nav_bringup x80sv_real.launch.yaml robot_ip:=192.168.0.202
launch:
- arg: {name: namespace, default: x80sv, description: "namespace of the driver and navigator"}
- arg: {name: robot_ip, default: 192.168.0.201, description: "IPv4 address of the robot's WiFi module"}
- arg: {name: robot_port, default: "10001", description: "UDP port of the robot's PMS5005 channel"}
- arg: {name: goal_topic, default: goal_pose, description: "topic nav_fsm_node takes goals from (/goal_pose: RViz's goal tool)"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_x80sv_real)", description: "bag directory of the recorder (must not exist)"}
- let: {name: robot_config, value: "$(find-pkg-share robot_common)/config/x80sv.yaml"}
- group:
  - push-ros-namespace: {namespace: "$(var namespace)"}
  - node:
      pkg: x80sv_driver
      exec: x80sv_driver_node
      name: x80sv_driver
      output: screen
      param:
      - {from: "$(var robot_config)"}
      - {from: "$(find-pkg-share x80sv_driver)/config/x80sv_driver.yaml"}
      - {name: robot_ip, value: "$(var robot_ip)", type: str}
      - {name: robot_port, value: "$(var robot_port)", type: int}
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

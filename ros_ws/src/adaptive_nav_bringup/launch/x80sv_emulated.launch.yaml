# x80sv_emulator (an X80SV speaking PMS5005 over UDP on 127.0.0.1 in a world), x80sv_driver_node
# talking to it, and nav_fsm_node.
#   ros2 launch adaptive_nav_bringup x80sv_emulated.launch.yaml loss:=0.05
launch:
- arg: {name: namespace, default: x80sv, description: "namespace of the driver and navigator"}
- arg: {name: world, default: "$(find-pkg-share x80sv_driver)/worlds/box_arena.yaml", description: "world file of the emulator"}
- arg: {name: robot_port, default: "10001", description: "emulator UDP port (127.0.0.1)"}
- arg: {name: delay, default: "0.0", description: "one-way delay of the emulated robot's datagrams [s]"}
- arg: {name: loss, default: "0.0", description: "robot-to-host datagram loss probability"}
- arg: {name: goal_topic, default: goal_pose, description: "topic nav_fsm_node takes goals from (/goal_pose: RViz's goal tool)"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_x80sv_emulated)", description: "bag directory of the recorder (must not exist)"}
- let: {name: robot_config, value: "$(find-pkg-share robot_common)/config/x80sv.yaml"}
# The emulator is not a ROS node: an `executable` (a `node` would get --ros-args appended).
- executable:
    cmd: >-
      $(exec-in-pkg x80sv_emulator x80sv_driver) --host 127.0.0.1 --port $(var robot_port)
      --world $(var world) --delay $(var delay) --loss $(var loss)
    output: screen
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
      - {name: robot_ip, value: 127.0.0.1}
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

# The dissertation's altitude mission (1 m, 2 m, 1 m, 1.5 m, land; §5.6.1) with PV and with PV-MRAC
# on two simulated AR.Drones (namespaces /pv and /pv_mrac) under the 0.37 s loop delay.
#   ros2 launch adaptive_nav_bringup mission_demo.launch.yaml record:=true
# Fly it: a std_msgs/Empty on /pv/takeoff and /pv_mrac/takeoff, then on /pv/start_mission and
# /pv_mrac/start_mission; progress on /<controller>/altitude_controller/mission.
launch:
- arg: {name: delay, default: "0.37", description: "actuator transport delay of both drones [s]"}
- arg: {name: payload, default: "0.0", description: "payload attached from the start [kg], written as a float"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_mission_demo)", description: "bag directory of the recorder (must not exist)"}
- group:
  - include:
      file: "$(dirname)/drone_sim.launch.yaml"
      arg:
      - {name: namespace, value: pv}
      - {name: frame_prefix, value: pv/}
      - {name: controller, value: pv}
      - {name: delay, value: "$(var delay)"}
      - {name: payload, value: "$(var payload)"}
      - {name: noise, value: "0.002"}
      - {name: record, value: "false"}
- group:
  - include:
      file: "$(dirname)/drone_sim.launch.yaml"
      arg:
      - {name: namespace, value: pv_mrac}
      - {name: frame_prefix, value: pv_mrac/}
      - {name: controller, value: pv_mrac}
      - {name: delay, value: "$(var delay)"}
      - {name: payload, value: "$(var payload)"}
      - {name: noise, value: "0.002"}
      - {name: record, value: "false"}
- node: {pkg: mcap_bag, exec: record, args: "-a -o $(var bag)", output: screen, if: "$(var record)"}

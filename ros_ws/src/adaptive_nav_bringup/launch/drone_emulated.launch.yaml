# ardrone_emulator (an AR.Drone 2.0 over AT commands and navdata on 127.0.0.1), ardrone_driver_node
# talking to it, and altitude_controller. Every port is an argument, so several copies can run.
#   ros2 launch adaptive_nav_bringup drone_emulated.launch.yaml delay:=0.37
launch:
- arg: {name: namespace, default: ardrone, description: "namespace of the driver and controller"}
- arg: {name: controller, default: pv, description: "altitude control law: p, pd, pv, lqr, mrac, pd_mrac, pv_mrac, piv, l1"}
- arg: {name: delay, default: "0.0", description: "one-way delay of the emulated drone's AT commands [s]"}
- arg: {name: navdata_delay, default: "0.0", description: "one-way delay of the emulated drone's navdata [s]"}
- arg: {name: payload, default: "0.0", description: "payload added at the first take-off [kg]"}
- arg: {name: at_port, default: "5556", description: "emulator UDP port for AT commands (127.0.0.1)"}
- arg: {name: navdata_port, default: "5554", description: "emulator UDP port for navdata (127.0.0.1)"}
- arg: {name: video_port, default: "5555", description: "emulator TCP port for video (127.0.0.1)"}
- arg: {name: control_port, default: "5559", description: "emulator TCP control port (127.0.0.1)"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_drone_emulated)", description: "bag directory of the recorder (must not exist)"}
# The emulator is not a ROS node: an `executable` (a `node` would get --ros-args appended).
- executable:
    cmd: >-
      $(exec-in-pkg ardrone_emulator ardrone_driver) --host 127.0.0.1
      --at-port $(var at_port) --navdata-port $(var navdata_port)
      --video-port $(var video_port) --control-port $(var control_port)
      --command-delay $(var delay) --navdata-delay $(var navdata_delay) --payload-step 0:$(var payload)
    output: screen
- group:
  - push-ros-namespace: {namespace: "$(var namespace)"}
  - node:
      pkg: ardrone_driver
      exec: ardrone_driver_node
      name: ardrone_driver
      output: screen
      param:
      - {from: "$(find-pkg-share ardrone_driver)/config/ardrone_driver.yaml"}
      - {name: drone_ip, value: 127.0.0.1}
      - {name: at_port, value: "$(var at_port)", type: int}
      - {name: navdata_port, value: "$(var navdata_port)", type: int}
      - {name: control_vz_max, value: 1.0}
  - node:
      pkg: altitude_control
      exec: altitude_controller
      name: altitude_controller
      output: screen
      param:
      - {from: "$(find-pkg-share altitude_control)/config/altitude_controller.yaml"}
      - {name: controller, value: "$(var controller)", type: str}
      - {name: control_vz_max, value: 1.0}
- node: {pkg: mcap_bag, exec: record, args: "-a -o $(var bag)", output: screen, if: "$(var record)"}

# A real AR.Drone 2.0: ardrone_driver_node on the drone's own Wi-Fi (192.168.1.1) and
# altitude_controller. Nothing else is started.
#   ros2 launch adaptive_nav_bringup drone_real.launch.yaml controller:=pv_mrac
launch:
- arg: {name: namespace, default: ardrone, description: "namespace of the driver and controller"}
- arg: {name: controller, default: pv, description: "altitude control law: p, pd, pv, lqr, mrac, pd_mrac, pv_mrac, piv, l1"}
- arg: {name: drone_ip, default: 192.168.1.1, description: "IPv4 address of the drone"}
- arg: {name: at_port, default: "5556", description: "drone UDP port for AT commands"}
- arg: {name: navdata_port, default: "5554", description: "drone UDP port for navdata"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_drone_real)", description: "bag directory of the recorder (must not exist)"}
- group:
  - push-ros-namespace: {namespace: "$(var namespace)"}
  - node:
      pkg: ardrone_driver
      exec: ardrone_driver_node
      name: ardrone_driver
      output: screen
      param:
      - {from: "$(find-pkg-share ardrone_driver)/config/ardrone_driver.yaml"}
      - {name: drone_ip, value: "$(var drone_ip)", type: str}
      - {name: at_port, value: "$(var at_port)", type: int}
      - {name: navdata_port, value: "$(var navdata_port)", type: int}
  - node:
      pkg: altitude_control
      exec: altitude_controller
      name: altitude_controller
      output: screen
      param:
      - {from: "$(find-pkg-share altitude_control)/config/altitude_controller.yaml"}
      - {name: controller, value: "$(var controller)", type: str}
- node: {pkg: mcap_bag, exec: record, args: "-a -o $(var bag)", output: screen, if: "$(var record)"}

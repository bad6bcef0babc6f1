# Simulated AR.Drone 2.0 (quad_sim_node) flown by altitude_controller, optionally recorded.
#   ros2 launch adaptive_nav_bringup drone_sim.launch.yaml controller:=pv_mrac delay:=0.37
# Take off with a std_msgs/Empty on <namespace>/takeoff, then send a std_msgs/Float64 altitude on
# <namespace>/altitude_setpoint (or an Empty on <namespace>/start_mission for the waypoint mission).
launch:
- arg: {name: namespace, default: ardrone, description: "namespace of the drone's nodes and topics"}
- arg: {name: controller, default: pv, description: "altitude control law: p, pd, pv, lqr, mrac, pd_mrac, pv_mrac, piv, l1"}
- arg: {name: model, default: nonlinear, description: "plant model of the simulator: nonlinear, double_integrator, first_order, arx2, reduced2"}
- arg: {name: use_sim_time, default: "false", description: "true: the simulator publishes /clock and both nodes follow it"}
- arg: {name: delay, default: "0.0", description: "actuator transport delay of the simulated drone [s]"}
- arg: {name: payload, default: "0.0", description: "payload attached from the start [kg], written as a float"}
- arg: {name: noise, default: "0.0", description: "sonar altitude noise standard deviation [m]"}
- arg: {name: seed, default: "0", description: "seed of the simulated sonar noise (runs are deterministic per seed)"}
- arg: {name: control_vz_max, default: "1.0", description: "the drone's vertical-speed limit [m/s], given to the simulator and the controller alike (the dissertation's 1 m/s)"}
- arg: {name: frame_prefix, default: "", description: "prefix of the drone's TF frame ids (e.g. pv/), to tell drones apart"}
- arg: {name: record, default: "false", description: "true: record every topic with mcap_bag record"}
- arg: {name: bag, default: "$(anon rosbag2_drone_sim)", description: "bag directory of the recorder (must not exist)"}
- group:
  - push-ros-namespace: {namespace: "$(var namespace)"}
  - node:
      pkg: quad_sim
      exec: quad_sim_node
      name: quad_sim
      output: screen
      param:
      - {name: model, value: "$(var model)", type: str}
      - {name: use_sim_time, value: "$(var use_sim_time)", type: bool}
      - {name: actuator_delay, value: "$(var delay)", type: float}
      - {name: noise_std, value: "$(var noise)", type: float}
      - {name: payload_schedule, value: "[0.0, $(var payload)]"}
      - {name: seed, value: "$(var seed)", type: int}
      - {name: frame_prefix, value: "$(var frame_prefix)", type: str}
      - {name: control_vz_max, value: "$(var control_vz_max)", type: float}
  - node:
      pkg: altitude_control
      exec: altitude_controller
      name: altitude_controller
      output: screen
      param:
      - {from: "$(find-pkg-share altitude_control)/config/altitude_controller.yaml"}
      - {name: controller, value: "$(var controller)", type: str}
      - {name: use_sim_time, value: "$(var use_sim_time)", type: bool}
      - {name: control_vz_max, value: "$(var control_vz_max)", type: float}
- node: {pkg: mcap_bag, exec: record, args: "-a -o $(var bag)", output: screen, if: "$(var record)"}

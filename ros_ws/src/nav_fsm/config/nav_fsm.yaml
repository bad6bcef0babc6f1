# nav_fsm_node: the navigator's parameters (defaults shown). Load with the robot geometry:
#   --ros-args --params-file $(share robot_common)/config/x80sv.yaml \
#              --params-file $(share nav_fsm)/config/nav_fsm.yaml
nav_fsm:
  ros__parameters:
    control_rate: 20.0         # Hz
    odom_timeout: 0.5          # s without odom → stop
    sensor_timeout: 1.0        # s without range data → stop
    tracking: heading_pid      # heading_pid (3.33)-(3.35) | look_ahead (3.36)-(3.38)
    cruise_speed: 0.3          # a of Figure 3.9a [m/s]
    gtg_shape: 4.0             # b of Figure 3.9a [1/m]
    ao_gain: 0.02              # c of Figure 3.9b
    ao_epsilon: 0.05           # ε of Figure 3.9b
    blend_beta: 10.0           # β of (3.24)
    unsafe_distance: 0.08      # m, footprint clearance → avoid_obstacle
    wall_distance: 0.2         # m, Δ held in follow-wall
    wall_speed: 0.2            # m/s along the boundary
    min_dwell: 0.3             # s, Zeno guard
    position_tolerance: 0.05   # m
    heading_tolerance: 0.05    # rad
    heading_kp: 5.0            # heading PID (3.34), dissertation §6.2.1
    heading_ki: 0.01
    heading_kd: 0.1
    look_ahead: 0.1            # m, k of (3.36)

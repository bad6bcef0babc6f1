# unicycle_sim_node: the simulated X80SV (drop-in for x80sv_driver_node). Load together with the
# robot geometry:
#   --ros-args --params-file $(share robot_common)/config/x80sv.yaml \
#              --params-file $(share quad_sim)/config/unicycle_sim.yaml
# The values below are the node's defaults (checked against unicycle_sim_node's SPEC by a test;
# the parameters shared with x80sv_driver_node come from robot_common.x80sv_interface).
unicycle_sim:
  ros__parameters:
    world: ""                  # world file path or shipped world name (empty_arena, office_room, corridor, cluttered); "" = no obstacles
    start: [0.0, 0.0, 0.0]     # x [m], y [m], yaw [rad] in the world (= odom) frame
    actuator_delay: 0.0        # s, cmd_vel → wheels
    sensor_delay: 0.0          # s, applies to odom, joint_states and the range sensors
    noise_std: 0.0             # relative wheel ground-speed noise (slip variation), redrawn every 0.1 s
    slip: 0.0                  # constant fraction of wheel speed lost at the ground
    sensor_noise: true         # range sensors carry their configured noise_std
    seed: 0
    real_time_factor: 1.0      # != 1 (or use_sim_time) → /clock is published
    step: 0.001                # s, integration step
    sim_tick: 0.01             # s of simulated time per timer callback
    sensor_rate: 10.0          # Hz, ir_* / sonar_* / collision
    odom_rate: 50.0            # Hz, odom / joint_states
    stamped: false             # cmd_vel as geometry_msgs/TwistStamped
    cmd_vel_timeout: 0.5       # s without cmd_vel → stop (0.05 … 10; the driver's watchdog, same range)
    publish_tf: true           # odom -> base_link on /tf (false: a localisation node owns it)
    frame_prefix: ""           # prepended verbatim to every frame id, e.g. "robot_a/"
    diagnostics_period: 1.0    # s, /diagnostics

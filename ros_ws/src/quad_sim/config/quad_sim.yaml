# quad_sim_node parameters (the simulated AR.Drone 2.0). Every value here is the node's default;
# see quad_sim/nodes/quad_sim_node.py for the topic interface.
quad_sim:
  ros__parameters:
    model: nonlinear            # nonlinear | double_integrator | first_order | arx2 | reduced2
    preset: ardrone2            # ardrone2 | dissertation_sim
    actuator_delay: 0.0         # s, changeable at run time (ros2 param set)
    sensor_delay: 0.0           # s, changeable at run time
    rate: 15.384615384615385    # Hz = 1 / 0.065 s, the drone's navdata sample time
    noise_std: 0.0              # m, sonar altitude noise
    seed: 0
    payload_schedule: [0.0, 0.0]  # flat [t0, kg0, t1, kg1, ...] (total kg at sim time t), e.g. [5.0, 0.1, 20.0, 0.0]
    hanging_payload: [0.0, 0.0]   # [kg, rope length m], nonlinear model only, e.g. [0.1, 0.45]; kg 0 = none
    real_time_factor: 1.0
    cmd_vel_timeout: 0.5        # s without cmd_vel → hover
    cmd_vel_units: normalized   # ardrone_autonomy: fractions of the limits; si: rad, m/s, rad/s
    step: 0.001                 # s, RK4 step
    sim_tick: 0.01              # s of simulated time per timer callback
    euler_angle_max: 0.21       # rad
    control_vz_max: 0.7         # m/s (the driver's default; 700 is read as ardrone_autonomy's mm/s)
    control_yaw: 1.75           # rad/s
    altitude_max: 3.0           # m (3000: mm)
    altitude_min: 0.05          # m (50: mm)
    navdata_demo: 1             # accepted as the driver does (the simulator publishes at rate)
    takeoff_altitude: 1.0       # m
    sonar_max_range: 6.0        # m
    sonar_field_of_view: 0.7    # rad
    publish_tf: true           # odom -> base_link on /tf (false: a localisation node owns it)
    frame_prefix: ""           # prepended verbatim to every frame id, e.g. "ardrone_a/"

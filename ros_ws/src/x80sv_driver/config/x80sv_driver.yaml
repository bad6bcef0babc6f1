# x80sv_driver_node link and protocol settings (docs/protocols/x80sv_pms5005.md). Load together with
# x80sv.yaml (the robot geometry, read-only hardware constants):
#   ./run x80sv_driver x80sv_driver_node --ros-args --params-file .../x80sv.yaml --params-file .../x80sv_driver.yaml
# Values marked "uncertain" are facts the public sources disagree on; the default is the spec's
# recommendation.
x80sv_driver:
  ros__parameters:
    robot_ip: 192.168.0.201          # ROS default and shipped yaml (.202/.203 also occur: per robot)
    robot_port: 10001                # PMS5005 channel of the WFS802b WiFi module
    cmd_vel_timeout: 0.5             # s, stale cmd_vel -> wheels stopped (watchdog trip)
    stamped: false                   # cmd_vel type: Twist (false) or TwistStamped (true)
    link_timeout: 2.0                # s without robot data = link lost (Dr Robot COMM_LOST_TH)
    keepalive_period: 0.1            # s, FF [01] heartbeat (DrRobotSDK 100 ms)
    reconnect_backoff_initial: 0.5   # s, doubled after every failed attempt ...
    reconnect_backoff_max: 5.0       # s, ... up to this
    command_period: 0.1              # s, the active velocity command is repeated this often
    poll_rate: 100.0                 # Hz, non-blocking socket polling
    diagnostics_period: 1.0          # s
    velocity_pid: [15, 0, 0]         # Kp, Kd, Ki_x100 (SaxionLED X80SV); uncertain Ki scale (§4.4)
    send_setup: true                 # encoder usage + velocity mode + PID + resume at connect (§8)
    encoder_direction_set_is_positive: true   # uncertain (§5.1, §12.10): Dr Robot's reading
    motor_voltage_scale: 24.0        # V at A/D 4095 (Jaguar boards 34.498)
    ir_adc_full_scale: 4096.0        # Sharp formula constant; Dr Robot Java demo uses 4028 (§6.2)
    publish_tf: true                 # odom -> base_link on /tf (false: a localisation node owns it)
    frame_prefix: ""                 # prepended verbatim to every frame id, e.g. "robot_a/"

# x80sv_driver_node: its own parameters and endpoints, before robot_common's node_specs/x80sv_pair.yaml (schema: robot_common/README.md)
executable: x80sv_driver_node
node_name: x80sv_driver
description: 'Dr Robot X80SV driver: PMS5005 over UDP <-> cmd_vel, odom, range sensors, battery, TF.'
parameters:
  robot_ip:
    type: string
    default_value: 192.168.0.201
    description: IP address (or host name) of the robot WiFi module
    read_only: true
  robot_port:
    type: int
    default_value: 10001
    description: UDP port of the PMS5005 channel
    validation:
      bounds<>: [1, 65535]
    read_only: true
  link_timeout:
    type: double
    default_value: 2.0
    description: no robot data for this long = link lost
    validation:
      bounds<>: [0.2, 30.0]
    read_only: true
    unit: s
  keepalive_period:
    type: double
    default_value: 0.1
    description: heartbeat period
    validation:
      bounds<>: [0.01, 2.0]
    read_only: true
    unit: s
  reconnect_backoff_initial:
    type: double
    default_value: 0.5
    description: first reconnection delay
    validation:
      bounds<>: [0.05, 30.0]
    read_only: true
    unit: s
  reconnect_backoff_max:
    type: double
    default_value: 5.0
    description: longest reconnection delay
    validation:
      bounds<>: [0.05, 120.0]
    read_only: true
    unit: s
  command_period:
    type: double
    default_value: 0.1
    description: repeat the active velocity command this often
    validation:
      bounds<>: [0.01, 1.0]
    read_only: true
    unit: s
  poll_rate:
    type: double
    default_value: 100.0
    description: socket polling rate
    validation:
      bounds<>: [5.0, 1000.0]
    read_only: true
    unit: Hz
  velocity_pid:
    type: int[]
    default_value: [15, 0, 0]
    description: wheel velocity PID Kp, Kd, Ki_x100 sent at connect
    validation:
      element_bounds<>: [0, 65535]
    read_only: true
  send_setup:
    type: bool
    default_value: true
    description: send sensor usage, control mode, PID and resume for the wheel channels at connect
    read_only: true
  encoder_direction_set_is_positive:
    type: bool
    default_value: true
    description: encoder direction bit set means positive speed (Dr Robot reading)
    read_only: true
  motor_voltage_scale:
    type: double
    default_value: 24.0
    description: V at A/D 4095 of the motor supply (Jaguar 34.498)
    validation:
      bounds<>: [1.0, 100.0]
    read_only: true
    unit: V
  ir_adc_full_scale:
    type: double
    default_value: 4096.0
    description: 'A/D full scale in the Sharp IR formula (Dr Robot Java demo: 4028)'
    validation:
      bounds<>: [3000.0, 5000.0]
    read_only: true

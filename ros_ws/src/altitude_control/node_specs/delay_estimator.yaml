# delay_estimator: its parameters and endpoints, declared once (schema: robot_common/README.md)
executable: delay_estimator
node_name: delay_estimator
description: online estimate of the altitude P loop's delay from its setpoint steps (fits of (3.106))
parameters:
  stamp_source:
    type: string
    default_value: header
    description: 'altitude time: header (Range stamp) or receipt (node clock)'
    validation:
      one_of<>:
      - [header, receipt]
    read_only: true
  max_stamp_skew:
    type: double
    default_value: 1.0
    description: a stamp further than this from the node clock is not used
    validation:
      bounds<>: [0.01, 1000000.0]
    unit: s
  diagnostics_period:
    type: double
    default_value: 1.0
    description: /diagnostics period
    validation:
      bounds<>: [0.1, 60.0]
    unit: s
  command_units:  # choices: altitude_control.output_units.OUTPUT_UNITS (equal by test/test_node_specs.py)
    type: string
    default_value: normalized
    description: >-
      what the observed cmd_vel.linear.z carries (the controller's output_units): normalized (fraction of control_vz_max)
      or si (m/s)
    validation:
      one_of<>:
      - [normalized, si]
  control_vz_max:
    type: double
    default_value: 0.7
    description: the drone's control_vz_max, the unit of a normalized command
    validation:
      bounds<>: [0.2, 2.0]
    unit: m/s
topics:
- name: sonar_height
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: the altitude
- name: altitude_setpoint
  type: std_msgs/msg/Float64
  direction: sub
  qos: reliable
  description: setpoint of the observed loop
- name: cmd_vel
  type: geometry_msgs/msg/Twist
  direction: sub
  qos: sensor
  description: the loop's vertical-speed command (command_units)
- name: delay_estimator/delay
  type: std_msgs/msg/Float64
  direction: pub
  qos: state
  description: combined loop delay [s]
- name: delay_estimator/estimate
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: state
  description: the estimate with its intervals, on every fitted window
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: the same, periodically

# altitude_controller: its parameters and endpoints, declared once (schema: robot_common/README.md)
executable: altitude_controller
node_name: altitude_controller
description: >-
  the dissertation's altitude controllers (P, PD, PV, LQR, MRAC, PD-MRAC, PV-MRAC, PIV, L1) for the AR.Drone 2.0,
  with waypoint missions (topic and action)
parameters:
  stale_timeout:
    type: double
    default_value: 0.5
    description: no altitude for this long → zero vertical speed, diagnostics WARN
    validation:
      bounds<>: [0.05, 10.0]
    unit: s
  non_hover_flag:
    type: double
    default_value: 0.01
    description: angular.x sent with every command so that it is never the auto-hover
    validation:
      bounds<>: [1.0e-05, 0.1]
  mission_tolerance:
    type: double
    default_value: 0.1
    description: a waypoint is reached within this altitude error
    validation:
      bounds<>: [0.01, 1.0]
    unit: m
  mission_approach_timeout:
    type: double
    default_value: 30.0
    description: a waypoint not reached within this time fails the mission
    validation:
      bounds<>: [1.0, 600.0]
    unit: s
  diagnostics_period:
    type: double
    default_value: 1.0
    description: period of /diagnostics
    validation:
      bounds<>: [0.1, 10.0]
    unit: s
  control_vz_max:
    type: double
    default_value: 0.7
    description: >-
      the drone's control_vz_max (set both alike): the unit of the normalized output and a bound on the saturation
    validation:
      bounds<>: [0.2, 2.0]
    unit: m/s
  output_units:  # choices: altitude_control.output_units.OUTPUT_UNITS (equal by test/test_node_specs.py)
    type: string
    default_value: normalized
    description: >-
      what cmd_vel.linear.z carries: normalized (fraction of control_vz_max, ardrone_autonomy's cmd_vel) or si (m/s);
      match the drone's cmd_vel_units
    validation:
      one_of<>:
      - [normalized, si]
  altitude_source:
    type: string
    default_value: sonar_height
    description: 'altitude input: sonar_height (Range) or odom (Odometry pose z)'
    validation:
      one_of<>:
      - [sonar_height, odom]
    read_only: true
  velocity_source:
    type: string
    default_value: hpf
    description: >-
      velocity feedback: hpf (estimated from the altitude) or odom (twist.linear.z; needs altitude_source odom)
    validation:
      one_of<>:
      - [hpf, odom]
    read_only: true
  frame_id:
    type: string
    default_value: base_link
    description: frame_id of the state messages
    read_only: true
  mission:  # default: altitude_control.missions.DISSERTATION_MISSION, flattened (equal by test/test_node_specs.py)
    type: double[]
    default_value: [1.0, 5.0, 2.0, 5.0, 1.0, 5.0, 1.5, 12.5]
    description: waypoints as a flat list [altitude0, dwell0, altitude1, dwell1, ...] (m, s)
    validation:
      lower_element_bounds<>: [0.0]
  land_at_end:
    type: bool
    default_value: true
    description: send land at the end of a mission
topics:
- name: sonar_height
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: altitude (altitude_source sonar_height)
- name: odom
  type: nav_msgs/msg/Odometry
  direction: sub
  qos: sensor
  description: altitude and climb rate (altitude_source odom)
- name: altitude_setpoint
  type: std_msgs/msg/Float64
  direction: sub
  qos: reliable
  description: fly to this altitude [m] (aborts a running mission)
- name: start_mission
  type: std_msgs/msg/Empty
  direction: sub
  qos: reliable
  description: fly the mission parameter
- name: stop_mission
  type: std_msgs/msg/Empty
  direction: sub
  qos: reliable
  description: abort the running mission
- name: cmd_vel
  type: geometry_msgs/msg/Twist
  direction: pub
  qos: reliable
  description: linear.z in output_units, angular.x = non_hover_flag
- name: altitude_controller/state
  type: adaptive_nav_interfaces/msg/ControllerState
  direction: pub
  qos: reliable
  description: one sample of the controller per control period
- name: altitude_controller/mission
  type: std_msgs/msg/String
  direction: pub
  qos: reliable
  description: mission progress on every change
- name: land
  type: std_msgs/msg/Empty
  direction: pub
  qos: reliable
  description: sent at the end of a mission with land_at_end
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: altitude loop status
- name: altitude_mission
  type: adaptive_nav_interfaces/action/AltitudeMission
  direction: action
  description: fly waypoints with feedback, a result and cancel

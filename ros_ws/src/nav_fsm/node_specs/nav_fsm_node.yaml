# nav_fsm_node: its parameters and endpoints, declared once (schema: robot_common/README.md)
executable: nav_fsm_node
node_name: nav_fsm
description: >-
  go-to-goal / avoid-obstacle / follow-wall navigation of the X80SV (the dissertation, Figure 3.12), with a navigate_to_pose
  action
parameters:
  control_rate:
    type: double
    default_value: 20.0
    description: navigator update rate
    validation:
      bounds<>: [1.0, 200.0]
    read_only: true
    unit: Hz
  odom_timeout:
    type: double
    default_value: 0.5
    description: stop when no odom for this long
    validation:
      bounds<>: [0.01, 60.0]
    unit: s
  sensor_timeout:
    type: double
    default_value: 1.0
    description: >-
      stop when no range reading for this long; a single sensor older than this counts as invalid
    validation:
      bounds<>: [0.01, 60.0]
    unit: s
  stamped:
    type: bool
    default_value: false
    description: publish cmd_vel as geometry_msgs/TwistStamped
    read_only: true
  odom_frame:
    type: string
    default_value: odom
    description: frame of odometry, of the goals it drives to and of path/goal (frame_prefix is prepended)
    read_only: true
  base_frame:
    type: string
    default_value: base_link
    description: robot body frame (TwistStamped header; frame_prefix is prepended)
    read_only: true
  frame_prefix:
    type: string
    default_value: ''
    description: prepended verbatim to odom_frame and base_frame, as the robot nodes do (e.g. "x80sv/")
    read_only: true
  feedback_rate:
    type: double
    default_value: 4.0
    description: navigate_to_pose feedback rate
    validation:
      bounds<>: [0.1, 50.0]
    read_only: true
    unit: Hz
  path_resolution:
    type: double
    default_value: 0.05
    description: >-
      nav_fsm/path keeps a pose once the robot moved this far (or turned by 0.2 rad) since the last kept one
    validation:
      bounds<>: [0.001, 10.0]
    unit: m
  path_max_poses:
    type: int
    default_value: 2000
    description: nav_fsm/path holds at most this many poses (the oldest are dropped)
    validation:
      bounds<>: [2, 100000]
  tf_cache_time:
    type: double
    default_value: 10.0
    description: seconds of /tf history kept for goal transforms
    validation:
      bounds<>: [0.5, 600.0]
    read_only: true
    unit: s
topics:
- name: odom
  type: nav_msgs/msg/Odometry
  direction: sub
  qos: sensor
  description: wheel odometry
- name: ir_0
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_1
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_2
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_3
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_4
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_5
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: ir_6
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: ir range reading
- name: sonar_0
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: sonar range reading
- name: sonar_1
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: sonar range reading
- name: sonar_2
  type: sensor_msgs/msg/Range
  direction: sub
  qos: sensor
  description: sonar range reading
- name: goal_pose
  type: geometry_msgs/msg/PoseStamped
  direction: sub
  qos: reliable
  description: a goal (pre-empts the current)
- name: /tf
  type: tf2_msgs/msg/TFMessage
  direction: sub
  qos: tf
  description: transforms for goals in other frames
- name: /tf_static
  type: tf2_msgs/msg/TFMessage
  direction: sub
  qos: tf_static
  description: fixed transforms
- name: cmd_vel
  type: geometry_msgs/msg/Twist
  direction: pub
  qos: reliable
  description: velocity command (TwistStamped with stamped:=true)
- name: nav_fsm/mode
  type: adaptive_nav_interfaces/msg/NavMode
  direction: pub
  qos: state
  description: mode of the automaton, on every change
- name: nav_fsm/goal
  type: geometry_msgs/msg/PoseStamped
  direction: pub
  qos: state
  description: active goal, odometry frame
- name: nav_fsm/path
  type: nav_msgs/msg/Path
  direction: pub
  qos: state
  description: driven path (decimated, bounded)
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: navigation status, 1 Hz
- name: navigate_to_pose
  type: adaptive_nav_interfaces/action/NavigateToPose
  direction: action
  description: drive to a pose with feedback, result and cancel

# The X80SV pair's one table: x80sv_driver_node and unicycle_sim_node are both built from it (schema: robot_common/README.md)
description: the X80SV pair (x80sv_driver_node, unicycle_sim_node)
notes: >-
  Load the robot description with --params-file <robot_common share>/config/x80sv.yaml; the defaults above are its
  values.
parameters:
  cmd_vel_timeout:
    type: double
    default_value: 0.5
    description: stop the wheels when the last cmd_vel is older than this (watchdog)
    validation:
      bounds<>: [0.05, 10.0]
    unit: s
  stamped:
    type: bool
    default_value: false
    description: cmd_vel is geometry_msgs/TwistStamped instead of Twist
    read_only: true
  publish_tf:
    type: bool
    default_value: true
    description: >-
      broadcast odom -> base_link on /tf with every odom (false when a localisation node owns that transform)
    read_only: true
  frame_prefix:
    type: string
    default_value: ''
    description: prepended verbatim to every frame id (robot_state_publisher rule), e.g. "robot_a/"
    read_only: true
  diagnostics_period:
    type: double
    default_value: 1.0
    description: /diagnostics publishing period
    validation:
      bounds<>: [0.1, 60.0]
    read_only: true
    unit: s
topics:
- name: cmd_vel
  type: geometry_msgs/msg/Twist
  direction: sub
  qos: command
  description: >-
    linear.x [m/s], angular.z [rad/s] (TwistStamped with stamped:=true); best effort: matches reliable and best-effort
    publishers
- name: odom
  type: nav_msgs/msg/Odometry
  direction: pub
  qos: reliable
  description: odom -> base_link, pose and twist with covariance
- name: joint_states
  type: sensor_msgs/msg/JointState
  direction: pub
  qos: reliable
  description: 'left_wheel_joint, right_wheel_joint: angle [rad], speed [rad/s]'
- name: battery
  type: sensor_msgs/msg/BatteryState
  direction: pub
  qos: reliable
  description: motor supply (REP 145 signs)
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: link or simulation status, counters, watchdog trips
- name: /tf
  type: tf2_msgs/msg/TFMessage
  direction: pub
  qos: tf
  description: odom -> base_link (publish_tf)
- name: /tf_static
  type: tf2_msgs/msg/TFMessage
  direction: pub
  qos: tf_static
  description: base_link -> every range sensor
- name: robot_description
  type: std_msgs/msg/String
  direction: pub
  qos: state
  description: the URDF

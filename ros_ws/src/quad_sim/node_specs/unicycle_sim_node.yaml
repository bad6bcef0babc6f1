# unicycle_sim_node: its own parameters and endpoints, before robot_common's node_specs/x80sv_pair.yaml (schema: robot_common/README.md)
executable: unicycle_sim_node
node_name: unicycle_sim
description: >-
  Simulated Dr Robot X80SV (unicycle kinematics, ray-cast IR/sonar in a 2-D world), a drop-in for x80sv_driver_node.
parameters:
  world:
    type: string
    default_value: ''
    description: world file path or shipped world name; empty = no obstacles
    read_only: true
  start:
    type: double[]
    default_value: [0.0, 0.0, 0.0]
    description: initial pose [x, y, yaw] in the world/odom frame
    read_only: true
  actuator_delay:
    type: double
    default_value: 0.0
    description: command transport delay (changeable at run time)
    validation:
      bounds<>: [0.0, 10.0]
    unit: s
  sensor_delay:
    type: double
    default_value: 0.0
    description: measurement transport delay (changeable at run time)
    validation:
      bounds<>: [0.0, 10.0]
    unit: s
  noise_std:
    type: double
    default_value: 0.0
    description: relative wheel ground-speed noise (slip variation), std
    validation:
      bounds<>: [0.0, 1.0]
    read_only: true
  slip:
    type: double
    default_value: 0.0
    description: constant fraction of wheel speed lost at the ground
    validation:
      bounds<>: [0.0, 0.9]
    read_only: true
  sensor_noise:
    type: bool
    default_value: true
    description: add each range sensor's configured noise
    read_only: true
  seed:
    type: int
    default_value: 0
    description: seed of all noise (runs are deterministic per seed)
    validation:
      gt_eq<>: [0]
    read_only: true
  real_time_factor:
    type: double
    default_value: 1.0
    description: simulated seconds per wall second
    validation:
      bounds<>: [0.01, 100.0]
    read_only: true
  step:
    type: double
    default_value: 0.001
    description: integration step
    validation:
      bounds<>: [1.0e-05, 0.01]
    read_only: true
    unit: s
  sim_tick:
    type: double
    default_value: 0.01
    description: simulated time advanced per timer callback
    validation:
      bounds<>: [0.001, 0.1]
    read_only: true
    unit: s
  sensor_rate:
    type: double
    default_value: 10.0
    description: range sensor rate
    validation:
      bounds<>: [0.1, 1000.0]
    read_only: true
    unit: Hz
  odom_rate:
    type: double
    default_value: 50.0
    description: odom / joint_states rate
    validation:
      bounds<>: [0.1, 1000.0]
    read_only: true
    unit: Hz
topics:
- name: collision
  type: std_msgs/msg/Bool
  direction: pub
  qos: reliable
  description: true while the footprint touches a wall or obstacle (on every change and at sensor_rate)
- name: world_markers
  type: visualization_msgs/msg/MarkerArray
  direction: pub
  qos: state
  description: >-
    the world: bounds (LINE_STRIP) and obstacles (outline LINE_STRIP, fill TRIANGLE_LIST) in odom
- name: /clock
  type: rosgraph_msgs/msg/Clock
  direction: pub
  qos: clock
  description: when real_time_factor != 1 or use_sim_time

# ardrone_driver_node: its own parameters and endpoints, after robot_common's node_specs/ardrone_pair.yaml (schema: robot_common/README.md)
executable: ardrone_driver_node
node_name: ardrone_driver
description: >-
  The Parrot AR.Drone 2.0 over AT commands and navdata (UDP), with ardrone_autonomy's topics, services and parameters;
  quad_sim_node is its drop-in (robot_common.ardrone_interface).
parameters:
  drone_ip:
    type: string
    default_value: 192.168.1.1
    description: IPv4 address of the drone
    read_only: true
  at_port:
    type: int
    default_value: 5556
    description: drone UDP port for AT commands
    validation:
      bounds<>: [1, 65535]
    read_only: true
  navdata_port:
    type: int
    default_value: 5554
    description: drone UDP port for navdata
    validation:
      bounds<>: [1, 65535]
    read_only: true
  navdata_options:
    type: int
    default_value: 0
    description: full-mode option mask (bit n = tag n); 0 = keep the drone default
    validation:
      bounds<>: [0, 268435455]
    read_only: true
  realtime_navdata:
    type: bool
    default_value: true
    description: 'publish each navdata packet on receipt (false: at looprate)'
    read_only: true
  looprate:
    type: double
    default_value: 50.0
    description: publication rate when realtime_navdata is false (ardrone_autonomy's)
    validation:
      bounds<>: [1.0, 500.0]
    read_only: true
    unit: Hz
  command_period:
    type: double
    default_value: 0.03
    description: AT command period
    validation:
      bounds<>: [0.005, 1.0]
    read_only: true
    unit: s
  navdata_timeout:
    type: double
    default_value: 0.5
    description: 'no navdata for this long = link lost: hover, re-trigger'
    validation:
      bounds<>: [0.05, 10.0]
    read_only: true
    unit: s
  takeoff_timeout:
    type: double
    default_value: 5.0
    description: a take-off the drone does not report airborne within this is withdrawn
    validation:
      bounds<>: [0.5, 60.0]
    read_only: true
    unit: s
  outdoor:
    type: bool
    default_value: false
    description: outdoor flight (hull and limits)
    read_only: true
  config_ids:
    type: string
    default_value: ''
    description: session,profile,application ids (8 hex digits each) sent before each CONFIG; empty = none
    read_only: true
  diagnostics_period:
    type: double
    default_value: 1.0
    description: /diagnostics publication period
    validation:
      bounds<>: [0.05, 60.0]
    read_only: true
    unit: s
  land_on_shutdown:
    type: bool
    default_value: true
    description: send land at shutdown when flying

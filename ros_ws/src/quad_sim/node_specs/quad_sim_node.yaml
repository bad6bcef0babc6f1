# quad_sim_node: its own parameters and endpoints, after robot_common's node_specs/ardrone_pair.yaml (schema: robot_common/README.md)
executable: quad_sim_node
node_name: quad_sim
description: >-
  The simulated AR.Drone 2.0 (12-state quadrotor or a linear altitude plant, onboard controller, transport delay,
  payload), a drop-in for ardrone_driver_node (robot_common.ardrone_interface).
parameters:
  model:  # choices: quad_sim.drone_sim.MODELS (equal by test/test_node_specs.py)
    type: string
    default_value: nonlinear
    description: plant model
    validation:
      one_of<>:
      - [nonlinear, double_integrator, first_order, arx2, reduced2]
    read_only: true
  preset:  # choices: sorted(quad_sim.quadrotor.PRESETS) (equal by test/test_node_specs.py)
    type: string
    default_value: ardrone2
    description: quadrotor parameter set
    validation:
      one_of<>:
      - [ardrone2, dissertation_sim]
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
  rate:  # default: 1 / quad_sim.altitude_plants.ARDRONE_SAMPLE_TIME (equal by test/test_node_specs.py)
    type: double
    default_value: 15.384615384615383
    description: sensor publication rate in simulated time
    validation:
      bounds<>: [0.1, 1000.0]
    read_only: true
    unit: Hz
  noise_std:
    type: double
    default_value: 0.0
    description: sonar altitude noise standard deviation
    validation:
      bounds<>: [0.0, 1.0]
    read_only: true
    unit: m
  seed:
    type: int
    default_value: 0
    description: seed of the noise (runs are deterministic per seed)
    validation:
      gt_eq<>: [0]
    read_only: true
  payload_schedule:
    type: double[]
    default_value: [0.0, 0.0]
    description: >-
      flat list [t0, kg0, t1, kg1, ...]: total payload kg at simulated time t s (write floats); [0, 0] = none
    validation:
      lower_element_bounds<>: [0.0]
    read_only: true
  hanging_payload:
    type: double[]
    default_value: [0.0, 0.0]
    description: >-
      [kg, rope length m]: a mass hanging on a rope from take-off on (Case 2 of 5.6.2, nonlinear model only); kg
      0 = none
    validation:
      lower_element_bounds<>: [0.0]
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
    description: RK4 integration step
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
  takeoff_altitude:
    type: double
    default_value: 1.0
    description: altitude reached by take-off
    validation:
      bounds<>: [0.2, 5.0]
    read_only: true
    unit: m
topics:
- name: payload
  type: std_msgs/msg/Float64
  direction: sub
  qos: reliable
  description: total attached payload [kg], a step
- name: payload_mass
  type: std_msgs/msg/Float64
  direction: pub
  qos: state
  description: >-
    the attached payload [kg], published at start and at every step (topic or payload_schedule): the payload step
    as an event
- name: /clock
  type: rosgraph_msgs/msg/Clock
  direction: pub
  qos: clock
  description: simulated time, when real_time_factor != 1 or use_sim_time

# demo_publisher: its parameters and endpoints, declared once (schema: robot_common/README.md)
executable: demo_publisher
node_name: demo_publisher
description: >-
  Publishes the demo topics with deterministic contents (message k of each topic has the fields of mcap_bag.demo_content.content(type,
  k)); exits 0 after count messages per topic.
parameters:
  rate:
    type: double
    default_value: 20.0
    description: messages per topic per second
    validation:
      bounds<>: [0.1, 10000.0]
    read_only: true
    unit: Hz
  count:
    type: int
    default_value: 0
    description: messages per topic; 0 = until stopped
    validation:
      bounds<>: [0, 1000000000]
    read_only: true
  wait_for_subscribers:
    type: int
    default_value: 0
    description: subscribers every topic needs before publishing starts
    validation:
      bounds<>: [0, 100]
    read_only: true
  wait_timeout:
    type: double
    default_value: 20.0
    description: give up waiting for subscribers after this long
    validation:
      bounds<>: [0.0, 3600.0]
    read_only: true
    unit: s
  depth:
    type: int
    default_value: 1000
    description: publisher queue depth (reliable publishers)
    validation:
      bounds<>: [1, 100000]
    read_only: true

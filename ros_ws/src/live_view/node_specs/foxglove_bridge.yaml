# foxglove_bridge: its parameters and endpoints, declared once (schema: robot_common/README.md)
executable: foxglove_bridge
node_name: foxglove_bridge
description: >-
  The ROS graph over the Foxglove WebSocket protocol (foxglove-sdk): every topic as raw CDR with its ros2msg schema,
  client publish, parameters, services, connection graph, time, assets.
notes: >-
  Every other topic of the graph is advertised to clients and, while one subscribes, forwarded as raw CDR; topics
  that clients advertise are published into ROS.
parameters:
  port:
    type: int
    default_value: 8765
    description: TCP port of the WebSocket server (0 = any free port)
    validation:
      bounds<>: [0, 65535]
    read_only: true
  address:
    type: string
    default_value: 127.0.0.1
    description: address to bind (0.0.0.0 = every interface)
    read_only: true
  topic_whitelist:
    type: string[]
    default_value: [.*]
    description: regular expressions; topics that match one entirely are advertised
    read_only: true
  client_topic_whitelist:
    type: string[]
    default_value: [.*]
    description: regular expressions; topics clients may publish to
    read_only: true
  param_whitelist:
    type: string[]
    default_value: [.*]
    description: regular expressions on <node>.<param>; parameters exposed
    read_only: true
  service_whitelist:
    type: string[]
    default_value: [.*]
    description: regular expressions; services clients may call
    read_only: true
  asset_uri_allowlist:  # default: live_view.core.DEFAULT_ASSET_URI_ALLOWLIST (equal by test/test_node_specs.py)
    type: string[]
    default_value: ["^package://(?:[-\\w%]+/)*[-\\w%.]+\\.(?:dae|fbx|glb|gltf|jpeg|jpg|mtl|obj|png|stl|tif|tiff|urdf|webp|xacro)$"]
    description: >-
      regular expressions; package:// URIs clients may fetch (default: meshes, textures, URDF, xacro)
    read_only: true
  send_buffer_limit:
    type: int
    default_value: 10000000
    description: >-
      a message larger than a client's send buffer [bytes] is dropped (counted per topic on /diagnostics)
    validation:
      bounds<>: [1, 2147483647]
    read_only: true
    unit: bytes
  message_backlog_size:
    type: int
    default_value: 1024
    description: >-
      each client's send buffer [messages]; a slow client loses the oldest first (counted per client on /diagnostics)
    validation:
      bounds<>: [1, 1000000]
    read_only: true
  max_qos_depth:
    type: int
    default_value: 25
    description: largest depth of a bridge subscription
    validation:
      bounds<>: [1, 10000]
    read_only: true
  min_qos_depth:
    type: int
    default_value: 25
    description: >-
      smallest depth of a bridge subscription (the depth is the sum of the publishers' depths, clamped)
    validation:
      bounds<>: [1, 10000]
    read_only: true
  include_hidden:
    type: bool
    default_value: false
    description: advertise hidden topics and services (a segment starting with _)
    read_only: true
  graph_poll_period:
    type: double
    default_value: 1.0
    description: period of the graph scan for new topics and services
    validation:
      bounds<>: [0.05, 60.0]
    read_only: true
    unit: s
  capabilities:  # default: live_view.core.DEFAULT_CAPABILITIES; the list in the text: core.CAPABILITIES (equal by test/test_node_specs.py)
    type: string[]
    default_value: [clientPublish, parameters, parametersSubscribe, services, connectionGraph, assets]
    description: >-
      capabilities offered to clients (clientPublish, parameters, parametersSubscribe, services, connectionGraph,
      assets, time); time is added with use_sim_time
    read_only: true
topics:
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: 'foxglove_bridge: clients (totals) and one status per WebSocket client (slow-client drops)'
- name: /clock
  type: rosgraph_msgs/msg/Clock
  direction: sub
  qos: sensor
  description: 'with use_sim_time: sent to clients as time'

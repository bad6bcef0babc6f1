# The AR.Drone pair's one table: ardrone_driver_node and quad_sim_node are both built from it (schema: robot_common/README.md)
description: the AR.Drone pair (ardrone_driver_node, quad_sim_node)
parameters:
  cmd_vel_units:
    type: string
    default_value: normalized
    description: >-
      normalized: cmd_vel components are fractions of the limits (ardrone_autonomy); si: linear.x/y tilt [rad],
      linear.z [m/s], angular.z [rad/s]
    validation:
      one_of<>:
      - [normalized, si]
  euler_angle_max:
    type: double
    default_value: 0.21
    description: maximum tilt (control:euler_angle_max)
    validation:
      bounds<>: [0.01, 0.52]
    unit: rad
  control_vz_max:
    type: double
    default_value: 0.7
    description: maximum vertical speed [m/s]; ardrone_autonomy's mm/s (200-2000) accepted
    validation:
      bounds<>: [0.2, 2000.0]
  control_yaw:
    type: double
    default_value: 1.75
    description: maximum yaw rate (control:control_yaw)
    validation:
      bounds<>: [0.7, 6.11]
    unit: rad/s
  altitude_max:
    type: double
    default_value: 3.0
    description: altitude ceiling [m]; ardrone_autonomy's mm (500-100000) accepted
    validation:
      bounds<>: [0.5, 100000.0]
  altitude_min:
    type: double
    default_value: 0.05
    description: minimum altitude [m]; ardrone_autonomy's mm (50-10000) accepted
    validation:
      bounds<>: [0.05, 10000.0]
  cmd_vel_timeout:
    type: double
    default_value: 0.5
    description: hover when cmd_vel is older than this
    validation:
      bounds<>: [0.05, 10.0]
    unit: s
  navdata_demo:
    type: int
    default_value: 1
    description: >-
      ardrone_autonomy's navdata_demo: 1 (or true) demo navdata at 15 Hz, 0 (or false) full navdata at 200 Hz
    validation:
      one_of<>:
      - [0, 1]
    read_only: true
  sonar_max_range:
    type: double
    default_value: 6.0
    description: sonar maximum range
    validation:
      bounds<>: [0.5, 20.0]
    read_only: true
    unit: m
  sonar_field_of_view:
    type: double
    default_value: 0.7
    description: sonar cone
    validation:
      bounds<>: [0.01, 3.0]
    read_only: true
    unit: rad
  publish_tf:
    type: bool
    default_value: true
    description: >-
      broadcast odom -> base_link on /tf at the odometry rate (false when a localisation node owns that transform)
    read_only: true
  frame_prefix:
    type: string
    default_value: ''
    description: prepended verbatim to every frame id (robot_state_publisher rule), e.g. "ardrone_a/"
    read_only: true
topics:
- name: cmd_vel
  type: geometry_msgs/msg/Twist
  direction: sub
  qos: command
  description: motion command, ardrone_autonomy semantics (cmd_vel_units)
- name: takeoff
  type: std_msgs/msg/Empty
  direction: sub
  qos: reliable
  description: take off (hover at about 1 m)
- name: land
  type: std_msgs/msg/Empty
  direction: sub
  qos: reliable
  description: land
- name: reset
  type: std_msgs/msg/Empty
  direction: sub
  qos: reliable
  description: toggle the emergency state
- name: sonar_height
  type: sensor_msgs/msg/Range
  direction: pub
  qos: reliable
  description: ultrasound altitude [m] (REP 117)
- name: odom
  type: nav_msgs/msg/Odometry
  direction: pub
  qos: reliable
  description: pose (z = altitude) and body twist; child frame base_link
- name: imu
  type: sensor_msgs/msg/Imu
  direction: pub
  qos: reliable
  description: attitude, body rates, specific force
- name: battery
  type: sensor_msgs/msg/BatteryState
  direction: pub
  qos: reliable
  description: 3-cell LiPo
- name: navdata
  type: adaptive_nav_interfaces/msg/Navdata
  direction: pub
  qos: reliable
  description: ardrone_autonomy's Navdata fields and units
- name: state
  type: adaptive_nav_interfaces/msg/FlightState
  direction: pub
  qos: state
  description: flight state, on change and on every take-off/land/reset received (latched)
- name: /diagnostics
  type: diagnostic_msgs/msg/DiagnosticArray
  direction: pub
  qos: reliable
  description: link/simulator status, cmd_vel clipping, animations, camera
- name: flattrim
  type: std_srvs/srv/Empty
  direction: service
  description: flat trim (AT*FTRIM); refused while flying (logged)
- name: flattrim_trigger
  type: std_srvs/srv/Trigger
  direction: service
  description: flat trim with a success flag and reason
- name: setledanimation
  type: adaptive_nav_interfaces/srv/LedAnim
  direction: service
  description: LED animation (leds:leds_anim)
- name: setflightanimation
  type: adaptive_nav_interfaces/srv/FlightAnim
  direction: service
  description: flight animation (control:flight_anim); refused on the ground
- name: togglecam
  type: std_srvs/srv/Empty
  direction: service
  description: switch front/bottom camera (video:video_channel)
- name: setcamchannel
  type: adaptive_nav_interfaces/srv/CamSelect
  direction: service
  description: select the camera (video:video_channel)
- name: setrecord
  type: adaptive_nav_interfaces/srv/RecordEnable
  direction: service
  description: USB video recording (video:video_codec + userbox:userbox_cmd)
- name: calibrate_magnetometer
  type: std_srvs/srv/Trigger
  direction: service
  description: magnetometer calibration (AT*CALIB), only while flying
- name: emergency
  type: std_srvs/srv/Trigger
  direction: service
  description: cut the motors (emergency)
frames:
  sonar_height: sonar_link
  odom: odom
  imu: base_link
  battery: base_link
  navdata: base_link
  state: base_link

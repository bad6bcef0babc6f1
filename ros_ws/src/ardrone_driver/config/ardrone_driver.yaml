# ardrone_driver_node parameters (ardrone_autonomy's launch values: 0.21 rad, 700 mm/s, 1.75 rad/s).
# Run: ./run ardrone_driver ardrone_driver_node --ros-args --params-file <this file>
# Against the emulator: add -p drone_ip:=127.0.0.1 (and the emulator's ports if not the standard ones).
ardrone_driver:
  ros__parameters:
    drone_ip: 192.168.1.1
    at_port: 5556
    navdata_port: 5554
    navdata_demo: 1             # ardrone_autonomy's: 1 = 15 Hz demo navdata, 0 = full navdata at 200 Hz (true/false too)
    navdata_options: 0          # full-mode option mask, 0 = drone default
    command_period: 0.03        # s between AT datagrams (SDK: 20-30 ms)
    navdata_timeout: 0.5        # s without navdata = link lost (hover, re-trigger)
    cmd_vel_timeout: 0.5        # s: stale cmd_vel -> hover
    cmd_vel_units: normalized   # ardrone_autonomy: fractions of the limits; si: rad, m/s, rad/s
    realtime_navdata: true      # publish each navdata on receipt (false: at looprate)
    looprate: 50.0              # Hz, ardrone_autonomy's publication rate when realtime_navdata is false
    takeoff_timeout: 5.0        # s: a take-off the drone does not report airborne is withdrawn
    control_vz_max: 0.7         # m/s   (control:control_vz_max = 700 mm/s; 700 here is read as mm/s)
    euler_angle_max: 0.21       # rad   (control:euler_angle_max)
    control_yaw: 1.75           # rad/s (control:control_yaw)
    altitude_max: 3.0           # m     (control:altitude_max = 3000 mm; 3000 here is read as mm)
    altitude_min: 0.05          # m     (control:altitude_min = 50 mm; 50 here is read as mm)
    outdoor: false
    config_ids: ""              # "session,profile,application" for multi-configuration
    land_on_shutdown: true
    diagnostics_period: 1.0     # s
    publish_tf: true           # odom -> base_link on /tf (false: a localisation node owns it)
    frame_prefix: ""           # prepended verbatim to every frame id, e.g. "ardrone_a/"
    sonar_max_range: 6.0
    sonar_field_of_view: 0.7

# Dr Robot X80SV geometry: the one source of truth for the driver (x80sv_driver_node), the
# simulator (quad_sim unicycle_sim_node) and the navigator (nav_fsm_node). Load it with
#   --ros-args --params-file $(share robot_common)/config/x80sv.yaml
# `/**` applies it to every node that loads the file. Units SI, frames REP 103 (x forward, y left).
# Sources and the spread between them: docs/protocols/x80sv_pms5005.md §6 (recommendation: 756 counts/rev,
# r = 0.085 m, separation 0.283 m, SaxionLED measurement).
/**:
  ros__parameters:
    robot:
      wheel_radius: 0.085            # m
      wheel_separation: 0.283        # m, centre of left tyre to centre of right tyre
      encoder_counts_per_rev: 756    # quadrature counts per wheel revolution
      encoder_wrap: 32768            # 15-bit encoder position counter
      footprint_radius: 0.195        # m, circle used for collision checks (sonars sit 0.1915-0.194 m out)
      max_wheel_speed: 1.0           # m/s at the tyre (X80 manual: about 1 m/s)
      max_wheel_acceleration: 2.0    # m/s^2 at the tyre
      max_linear_speed: 0.5          # m/s, limit for commanded linear.x
      max_angular_speed: 2.5         # rad/s, limit for commanded angular.z
      left_motor_channel: 0
      right_motor_channel: 1
      left_motor_sign: 1             # PMS5005 sign of the left wheel for forward motion
      right_motor_sign: -1           # the right motor is mirror-mounted (SaxionLED convention)
    sensors:
      ir_frames: [ir_0_link, ir_1_link, ir_2_link, ir_3_link, ir_4_link, ir_5_link, ir_6_link]
      sonar_frames: [sonar_0_link, sonar_1_link, sonar_2_link]
      ir_0_link:
        pose: [0.1497, 0.1000, 0.5890]   # x, y [m], yaw [rad] in base_link (+33.75 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_1_link:
        pose: [0.1863, 0.0371, 0.1963]   # x, y [m], yaw [rad] in base_link (+11.25 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_2_link:
        pose: [0.1863, -0.0371, -0.1963]   # x, y [m], yaw [rad] in base_link (-11.25 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_3_link:
        pose: [0.1497, -0.1000, -0.5890]   # x, y [m], yaw [rad] in base_link (-33.75 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_4_link:
        pose: [0.0000, -0.1500, -1.5708]   # x, y [m], yaw [rad] in base_link (-90.00 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_5_link:
        pose: [-0.1700, 0.0000, 3.1416]   # x, y [m], yaw [rad] in base_link (+180.00 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      ir_6_link:
        pose: [0.0000, 0.1500, 1.5708]   # x, y [m], yaw [rad] in base_link (+90.00 deg)
        field_of_view: 0.0873          # rad (5 deg, narrow Sharp beam)
        min_range: 0.10
        max_range: 0.80
        noise_std: 0.005
        radiation_type: infrared
      sonar_0_link:
        pose: [0.1372, 0.1372, 0.7854]   # (+45.0 deg, 194.0 mm from centre)
        field_of_view: 0.5236          # rad (30 deg)
        min_range: 0.04
        max_range: 2.55
        noise_std: 0.01
        radiation_type: ultrasound
      sonar_1_link:
        pose: [0.1915, 0.0000, 0.0000]   # (+0.0 deg, 191.5 mm from centre)
        field_of_view: 0.5236          # rad (30 deg)
        min_range: 0.04
        max_range: 2.55
        noise_std: 0.01
        radiation_type: ultrasound
      sonar_2_link:
        pose: [0.1372, -0.1372, -0.7854]   # (-45.0 deg, 194.0 mm from centre)
        field_of_view: 0.5236          # rad (30 deg)
        min_range: 0.04
        max_range: 2.55
        noise_std: 0.01
        radiation_type: ultrasound

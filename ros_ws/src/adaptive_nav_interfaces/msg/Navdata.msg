# AR.Drone 2.0 navdata with the fields, order and units of ardrone_autonomy's Navdata message
# (topic navdata). ROS 2 requires lower-case field names, so ardrone_autonomy's camelCase names
# are spelled in snake case (batteryPercent -> battery_percent, magX -> mag_x, rotX -> rot_x);
# every other name, the order, the types and the units are ardrone_autonomy's. The REP 103
# topics imu, odom, sonar_height and battery carry the same data in SI units.

std_msgs/Header header            # stamp: navdata receive time; frame_id: the drone's base frame

float32 battery_percent          # battery [%], 0 = empty, 100 = full
uint32 state                      # major control state, as FlightState's codes 0-9

int32 mag_x                      # raw magnetometer
int32 mag_y
int32 mag_z

int32 pressure                    # barometer [Pa]
int32 temp                        # raw temperature

float32 wind_speed
float32 wind_angle
float32 wind_comp_angle

float32 rot_x                    # roll, left/right tilt [deg]
float32 rot_y                    # pitch, forward/backward tilt [deg]
float32 rot_z                    # yaw [deg]

int32 altd                        # estimated altitude [mm]

float32 vx                        # body-frame linear velocity [mm/s]
float32 vy
float32 vz

float32 ax                        # body-frame linear acceleration [g]
float32 ay
float32 az

uint8 motor1                      # motor PWM, 0-255
uint8 motor2
uint8 motor3
uint8 motor4

uint32 tags_count                 # detected tags
uint32[] tags_type
uint32[] tags_xc                  # tag centre, 0-1000 image-normalised units
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation        # [deg], [0, 360)
float32[] tags_distance

float32 tm                        # drone time since boot [us]

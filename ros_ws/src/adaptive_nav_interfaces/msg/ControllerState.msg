# One sample of the altitude controller (topic altitude_controller/state), one message per
# control period, in the spirit of control_msgs' controller states. Fields a controller does not
# have are NaN (the MRAC parameters of the fixed-gain controllers, the L1 estimates of the others).

std_msgs/Header header            # stamp: the sample time; frame_id: the drone's base frame

string controller_name            # pv, pv_mrac, pd_mrac, piv or l1
float64 setpoint                  # r, the altitude set-point [m]
float64 altitude                  # y, the measured altitude the controller used [m]
float64 error                     # r - y [m]
float64 reference_model_output    # y_m, the reference model's output [m]
float64 theta1                    # adaptive parameter theta_1 (MRAC)
float64 theta2                    # adaptive parameter theta_2 (MRAC)
float64 control                   # u after saturation, in output_units
float64 control_unsaturated       # u before saturation, in output_units
string output_units               # units of control: "m/s" (SI) or "fraction" of control_vz_max
string UNITS_SI = "m/s"                 # cmd_vel.linear.z in m/s (output_units:=si)
string UNITS_NORMALIZED = "fraction"    # ardrone_autonomy's fraction of control_vz_max (output_units:=normalized)
float64 velocity                  # vertical velocity used by the controller [m/s]
bool saturated                    # control != control_unsaturated: the controller's own limit
                                  # min(output_limit, control_vz_max) was reached (never the drone's)
bool stale                        # no altitude for stale_timeout: zero vertical speed is commanded
float64 integrator                # integral of (r - y) dt [m s] (piv)
float64 sigma_hat                 # L1 estimate of the matched uncertainty
float64 omega_hat                 # L1 estimate of the input gain
float64 prediction_error          # L1 state predictor error z_hat - z [m]

# Mission context (0 / empty when no mission runs), for plots of the waypoints.
uint32 waypoint_index             # the current waypoint, counted from 1 (0 = no mission)
uint32 waypoint_count             # waypoints in the running mission
float64 waypoint_altitude         # the current waypoint's altitude [m] (NaN = no mission)

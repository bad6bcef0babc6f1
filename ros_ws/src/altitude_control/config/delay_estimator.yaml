# delay_estimator parameters: the defaults (observing the P loop K_P = 1.31 of §3.2.6 at T_s = 65 ms).
# ./run altitude_control delay_estimator --ros-args --params-file <this file> [-p kp:=2.0]
# Names and ranges: altitude_control/online_delay.py (PARAMETERS) and nodes/delay_estimator.py.
delay_estimator:
  ros__parameters:
    kp: 1.31  # K_P of the observed P loop [1/s] (§3.2.6) [0.01, 100]
    sample_time: 0.065  # sample time T_s of the observed loop [s] [0.001, 1]
    saturation: 1.0  # vertical-speed saturation of the observed loop [m/s]; 0 = none [0, 10]
    window_length: 4.0  # step response collected after each setpoint step [s] [0.5, 60]
    min_step: 0.1  # a setpoint change of at least this is a step [m] [0.001, 10]
    min_window_length: 2.0  # a window cut short by the next step must be this long [s] [0.1, 60]
    settle_tolerance: 0.1  # the altitude must be this close to the old setpoint at a step [m] [0.001, 10]
    settle_time: 0.5  # the settling is checked over this long before the step [s] [0, 10]
    max_windows: 10  # the estimate combines the last N accepted windows [1, 1000]
    min_fit_percent: 90.0  # NRMSE fit [%] a window needs to be accepted [0, 100]
    fit_gain: true  # fit the plant gain K_g too (else it is gain0)
    gain0: 1.0  # plant gain K_g: initial guess, or the fixed value with fit_gain false [0.001, 20]
    delay0: 0.3  # initial guess of the delay [s] [0, 5]
    max_gap_samples: 5.0  # a window with an altitude gap of more samples than this is rejected [1, 1000]
    use_observed_kp: false  # fit with the K_P observed in cmd_vel (median u/(r - z)) instead of kp
    fit_step: 0.005  # integration step of the fitted model [s] [0.0005, 0.05]
    stamp_source: header  # altitude time: header (Range stamp) or receipt (node clock)
    max_stamp_skew: 1.0  # a stamp further than this from the node clock is not used [s] [0.01, 1e+06]
    diagnostics_period: 1.0  # /diagnostics period [s] [0.1, 60]
    command_units: normalized  # cmd_vel.linear.z of the observed loop: normalized (fraction of control_vz_max) or si
    control_vz_max: 0.7  # the drone's control_vz_max [m/s] [0.2, 2]

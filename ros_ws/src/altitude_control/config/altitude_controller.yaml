# altitude_controller parameters: the defaults (dissertation tuning for the AR.Drone 2.0, Td = 0.37 s).
# ./run altitude_control altitude_controller --ros-args --params-file <this file> [-p controller:=pv_mrac]
# Names, ranges and the reasons for each default: `altitude_controller --help`, altitude_control/node_defaults.py.
altitude_controller:
  ros__parameters:
    controller: pv  # control law: p, pd, pv, lqr, mrac, pd_mrac, pv_mrac, piv, l1
    sample_time: 0.065  # controller sample time Ts [s] (AR.Drone 2.0: 0.065) [0.005, 1]
    output_limit: 1.0  # saturation of the vertical-speed command |linear.z| [m/s] (§3.2.3.5.4) [0.05, 5]
    filter.natural_frequency: 38.0  # HPF natural frequency ω_f [rad/s] of the velocity estimate [1, 1000]
    filter.damping: 1.0  # HPF damping ξ_f [0.1, 5]
    reference_model.natural_frequency: 3.64  # MRAC reference model ω_n [rad/s] (3.98) [0.1, 50]
    reference_model.damping: 0.93  # MRAC reference model damping ξ (3.98) [0.05, 5]
    p.kp: 1.31  # P: proportional gain K_p [1/s] [0, 100]
    pd.kp: 2.0  # PD: proportional gain K_p [1/s] [0, 100]
    pd.kd: 0.3  # PD: derivative gain K_d [0, 10]
    pv.kp: 2.0  # PV: proportional gain K_p [1/s] (§7.4.1) [0, 100]
    pv.kv: 0.3  # PV: velocity gain K_v (§7.4.1) [0, 10]
    lqr.q_altitude: 4.0  # LQR: weight on the altitude error, Q[0,0] [0, 1e+06]
    lqr.q_velocity: 1.0  # LQR: weight on the vertical speed, Q[1,1] [0, 1e+06]
    lqr.r: 1.0  # LQR: weight on the control effort R [1e-06, 1e+06]
    lqr.design_model: reduced  # LQR design model: reduced (3.116) or black_box (3.112)
    mrac.gamma: 0.1  # MRAC: adaptation gain γ (3.105) [0, 10000]
    mrac.theta1_initial: 1.31  # MRAC: θ1(0) [-100, 100]
    mrac.theta2_initial: 1.31  # MRAC: θ2(0) [-100, 100]
    pd_mrac.kp: 2.0  # PD-MRAC: K_p [0, 100]
    pd_mrac.kd: 0.3  # PD-MRAC: K_d [0, 10]
    pd_mrac.gamma: 0.01  # PD-MRAC: γ [0, 10000]
    pv_mrac.kp: 2.0  # PV-MRAC: K_p (the conclusion prints 40, which oscillates here) [0, 100]
    pv_mrac.kv: 0.3  # PV-MRAC: K_v (the conclusion prints 1.0) [0, 10]
    pv_mrac.gamma: 0.01  # PV-MRAC: γ (conclusion) [0, 10000]
    piv.kp: 2.0  # PIV: proportional gain K_p [1/s] [0, 100]
    piv.ki: 1.0  # PIV: integral gain K_i [1/s²] on ∫(r − y) [0, 100]
    piv.kv: 0.7  # PIV: velocity gain K_v [0, 10]
    l1.kp: 1.5  # L1: baseline K_p of the desired dynamics A_m [1/s] [0.01, 100]
    l1.kv: 0.7  # L1: baseline K_v of A_m [0, 10]
    l1.bandwidth: 1.0  # L1: low-pass filter bandwidth K_g0 k [rad/s] of the control law [0.01, 100]
    l1.adaptation_gain: 50.0  # L1: adaptation rate Γ [0.01, 100000]
    l1.predictor_delay: 0.37  # L1: loop delay T_p [s] of the command driving the state predictor (rounded to samples; 0 = the textbook predictor) [0, 2]
    l1.omega_min: 0.5  # L1: lower bound of the input-gain estimate ω̂ [0.01, 10]
    l1.omega_max: 1.5  # L1: upper bound of the input-gain estimate ω̂ [0.01, 10]
    l1.sigma_max: 2.0  # L1: bound |σ̂| of the matched-disturbance estimate [m/s] [0.01, 100]
    stale_timeout: 0.5  # no altitude for this long [s] → zero vertical speed, diagnostics WARN [0.05, 10]
    non_hover_flag: 0.01  # angular.x sent with every command so that it is never the auto-hover [1e-05, 0.1]
    mission_tolerance: 0.1  # a waypoint is reached within this altitude error [m] [0.01, 1]
    mission_approach_timeout: 30.0  # a waypoint not reached within this time [s] fails the mission [1, 600]
    diagnostics_period: 1.0  # period of /diagnostics [s] [0.1, 10]
    control_vz_max: 0.7  # the drone's control_vz_max [m/s], set both alike [0.2, 2]
    output_units: normalized  # cmd_vel.linear.z: normalized (fraction of control_vz_max) or si (m/s)
    altitude_source: sonar_height  # or odom (read-only)
    velocity_source: hpf  # or odom, with altitude_source odom (read-only)
    frame_id: base_link  # frame_id of the state messages (read-only)
    mission: [1.0, 5.0, 2.0, 5.0, 1.0, 5.0, 1.5, 12.5]  # [altitude, dwell, ...] §5.6.1
    land_at_end: true

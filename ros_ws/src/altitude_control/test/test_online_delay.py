"""Online delay estimator (altitude_control.online_delay): step detection, per-window fits of
(3.106), the combined running estimate with its interval, and dropped-and-counted bad input."""

import math

import numpy as np
import pytest

from altitude_control.analysis.delay_fit import simulate_p_loop
from altitude_control.online_delay import (
    PARAMETERS,
    EstimatorConfig,
    OnlineDelayEstimator,
    combine_estimates,
    config_from_parameters,
    fit_window,
)
from quad_sim.drone_sim import DroneSimulator
from robot_common.ardrone_interface import FlightState

TS = 0.065
KP = 1.31


def continuous_record(delay, gain, levels, dwell=5.0, noise=0.003, seed=0):
    """The continuous loop (3.106) through a setpoint staircase, sampled at T_s, with noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, dwell * len(levels), TS)
    r = np.array(levels)[np.minimum((t // dwell).astype(int), len(levels) - 1)]
    z = simulate_p_loop(t, r, KP, delay, gain, 1.0, z0=levels[0]) + rng.normal(0.0, noise, len(t))
    return t, r, z


def sampled_loop_on_quad_sim(actuator_delay, levels, dwell=4.5, noise=0.005, seed=0):
    """quad_sim's first-order drone (3.122) with an actuator transport delay, closed by a P
    controller sampled at T_s (sample, command, hold): rows (t, r, z, u)."""
    sim = DroneSimulator(model='first_order', actuator_delay=actuator_delay, noise_std=noise, seed=seed)
    sim.takeoff()
    while sim.flight_state != FlightState.HOVERING:
        sim.advance(TS)
    t0, rows = sim.time, []
    for level in levels:
        for _ in range(int(round(dwell / TS))):
            z = sim.observation().sonar_altitude
            u = max(-1.0, min(1.0, KP * (level - z)))
            sim.set_command(0.0, 0.0, u, 0.0)
            rows.append((sim.time - t0, level, z, u))
            sim.advance(TS)
    return np.array(rows)


@pytest.fixture(scope='module')
def quad_sim_record():
    return sampled_loop_on_quad_sim(0.3, [1.0, 1.8, 1.0, 1.7, 1.0])


def feed(estimator, *columns):
    results = []
    for row in zip(*columns):
        results += estimator.update(*row)
    return results


def test_combine_estimates_weighting_birge_ratio_and_interval():
    m, se, ci, birge = combine_estimates([1.0, 2.0], [1.0, 2.0])
    assert m == pytest.approx((1.0 + 2.0 / 4) / 1.25)  # weights 1 and 1/4
    assert birge < 1 and se == pytest.approx(1 / math.sqrt(1.25))
    assert ci[1] - m == pytest.approx(12.706 * se, rel=1e-3)  # t(0.975, 1)
    # estimates scattering far beyond their errors: the error is scaled by the Birge ratio
    m, se, ci, birge = combine_estimates([0.30, 0.40, 0.35], [0.001] * 3)
    assert m == pytest.approx(0.35) and birge == pytest.approx(50.0)
    assert se == pytest.approx(0.05 / math.sqrt(3)) and ci[0] < 0.30 and ci[1] > 0.40
    m, se, ci, _ = combine_estimates([0.37], [0.01])
    assert ci == pytest.approx((0.37 - 1.96 * 0.01, 0.37 + 1.96 * 0.01), abs=1e-4)
    with pytest.raises(ValueError):
        combine_estimates([0.3, math.nan], [0.01, 0.01])
    with pytest.raises(ValueError):
        combine_estimates([], [])


def test_continuous_loop_delay_and_gain_within_tolerance_and_interval_contains_truth():
    """Four steps of the model itself (T_d = 0.37 s, the dissertation's loop delay; K_g = 0.9)."""
    t, r, z = continuous_record(0.37, 0.9, [1.0, 1.8, 1.0, 1.6, 0.9])
    est = OnlineDelayEstimator(EstimatorConfig(kp=KP, sample_time=TS))
    results = feed(est, t, r, z)
    assert [res.reason for res in results] == ['ok'] * 4
    e = est.estimate
    assert e.windows_used == 4 and est.steps_detected == 4
    assert e.delay == pytest.approx(0.37, abs=0.01)
    assert e.delay_ci95[0] < 0.37 < e.delay_ci95[1]
    assert e.delay_ci95[1] - e.delay_ci95[0] < 0.02
    assert e.gain_ci95[0] < 0.9 < e.gain_ci95[1]
    assert all(abs(d - 0.37) < 0.01 for d in e.window_delays)
    s = est.summary()
    assert s['delay_samples'] == pytest.approx(0.37 / TS, abs=0.2) and s['windows_used'] == 4


def test_sampled_loop_on_the_quad_sim_plant_gives_injected_plus_sample_delay(quad_sim_record):
    """quad_sim first-order drone, 0.3 s actuator delay, P loop at T_s = 65 ms: the loop delay the
    continuous model sees is the injected one plus part of a sample (measured: 0.3125 s)."""
    t, r, z, u = quad_sim_record.T
    est = OnlineDelayEstimator(EstimatorConfig(kp=KP, sample_time=TS))
    results = feed(est, t, r, z, u)
    assert [res.reason for res in results] == ['ok'] * 4
    e = est.estimate
    assert 0.3 <= e.delay <= 0.3 + TS / 2
    assert e.delay == pytest.approx(0.3125, abs=0.005)
    assert e.delay_ci95[0] <= e.delay <= e.delay_ci95[1] and e.delay_ci95[1] - e.delay_ci95[0] < 0.02
    assert e.gain == pytest.approx(1.0, abs=0.06)  # (3.122) K = 1; the hold adds a little
    assert e.observed_kp == pytest.approx(KP, abs=0.01)  # regressed from the commands


def test_observed_kp_rescues_a_wrong_configured_gain(quad_sim_record):
    t, r, z, u = quad_sim_record.T
    wrong = OnlineDelayEstimator(EstimatorConfig(kp=2.0))
    feed(wrong, t, r, z, u)
    assert abs(wrong.estimate.delay - 0.3125) > 0.03  # K_P error biases the delay
    fixed = OnlineDelayEstimator(EstimatorConfig(kp=2.0, use_observed_kp=True))
    results = feed(fixed, t, r, z, u)
    assert all(res.kp_used == pytest.approx(KP, abs=0.01) for res in results)
    assert fixed.estimate.delay == pytest.approx(0.3125, abs=0.005)


def test_bad_samples_are_dropped_and_counted_and_do_not_change_the_estimate():
    t, r, z = continuous_record(0.3, 1.0, [1.0, 1.8], dwell=5.0)
    clean = OnlineDelayEstimator()
    feed(clean, t, r, z)
    est = OnlineDelayEstimator()
    for k, row in enumerate(zip(t, r, z)):
        if k == 90:  # inside the step window
            est.add_altitude(row[0], math.inf)  # REP 117: no return
            est.add_altitude(row[0], -math.inf)  # REP 117: too close
            est.add_altitude(row[0], math.nan)  # invalid
            est.add_setpoint(row[0], math.nan)
            est.add_command(row[0], math.nan)
            est.add_altitude(row[0] - 1.0, 1.2)  # time going backwards
            est.add_altitude(row[0], 'junk')
        est.update(*row)
    assert est.dropped == {'altitude': 5, 'setpoint': 1, 'command': 1}
    assert est.received['altitude'] == len(t) and est.received['command'] == 0
    assert est.estimate.windows_used == 1
    assert est.estimate.delay == pytest.approx(clean.estimate.delay, abs=1e-12)
    assert est.estimate.delay == pytest.approx(0.3, abs=0.01)
    assert est.summary()['dropped_altitude'] == 5


def test_unsettled_interrupted_and_gappy_steps_are_rejected_and_counted():
    cfg = EstimatorConfig(window_length=4.0, min_window_length=2.0)
    est = OnlineDelayEstimator(cfg)
    # a loop that is still 0.5 m away from its setpoint when the step comes: unsettled
    for k in range(20):
        est.update(k * TS, 1.0, 0.5)
    est.update(20 * TS, 1.8, 0.5)
    assert est.rejected['unsettled'] == 1 and not est.collecting
    # settled, step, but the next step 1 s later cuts the window short: interrupted
    est = OnlineDelayEstimator(cfg)
    t = 0.0
    for _ in range(20):
        est.update(t, 1.0, 1.0)
        t += TS
    windows = est.add_setpoint(t, 1.8)
    assert est.collecting and windows == []
    for _ in range(15):
        t += TS
        est.update(t, None, 1.0)
    results = est.update(t + TS, 1.0, 1.0)
    assert [res.reason for res in results] == ['interrupted']
    assert est.rejected['interrupted'] == 1 and est.rejected['unsettled'] == 1  # z never followed
    assert est.estimate is None and est.steps_detected == 2
    # a window with a 1 s hole in the altitude stream: gap (rejected before fitting)
    est = OnlineDelayEstimator(cfg)
    t = 0.0
    for _ in range(20):
        est.update(t, 1.0, 1.0)
        t += TS
    est.add_setpoint(t, 1.8)
    results = []
    while t < 20 * TS + 4.5:
        t += TS
        if not (1.0 < t - 20 * TS < 2.0):
            results += est.update(t, None, 1.0 + min(1.0, t - 20 * TS) * 0.8)
    assert [res.reason for res in results] == ['gap'] and est.rejected['gap'] == 1


def test_small_setpoint_changes_are_not_steps_and_stay_in_the_window():
    est = OnlineDelayEstimator(EstimatorConfig(min_step=0.1))
    for k in range(20):
        est.update(k * TS, 1.0, 1.0)
    est.update(20 * TS, 1.05, 1.0)  # below min_step
    assert est.steps_detected == 0 and not est.collecting
    est.update(21 * TS, 1.5, 1.0)
    assert est.steps_detected == 1 and est.collecting


def test_sliding_window_follows_a_delay_change():
    """Delay 0.25 s for two steps, then 0.45 s: with max_windows = 2 the estimate moves to 0.45."""
    t1, r1, z1 = continuous_record(0.25, 1.0, [1.0, 1.6, 1.0], dwell=4.5, seed=1)
    t2, r2, z2 = continuous_record(0.45, 1.0, [1.0, 1.6, 1.0], dwell=4.5, seed=2)
    est = OnlineDelayEstimator(EstimatorConfig(max_windows=2, window_length=4.0))
    feed(est, t1, r1, z1)
    assert est.estimate.delay == pytest.approx(0.25, abs=0.01)
    feed(est, t2 + t1[-1] + TS, r2, z2)
    # the first step of the second record is from 1.0 to 1.0 (no step); two new windows
    assert est.estimate.windows_used == 2
    assert est.estimate.delay == pytest.approx(0.45, abs=0.01)
    assert est.estimate.delay_ci95[0] < 0.45 < est.estimate.delay_ci95[1]


def test_poor_fit_is_rejected():
    """A response that is no P loop at all (altitude jumps and stays 0.3 m short)."""
    cfg = EstimatorConfig(min_fit_percent=90.0)
    est = OnlineDelayEstimator(cfg)
    for k in range(20):
        est.update(k * TS, 1.0, 1.0)
    est.add_setpoint(20 * TS, 1.8)
    rng = np.random.default_rng(3)
    results = []
    for k in range(21, 21 + 70):
        results += est.update(k * TS, None, 1.0 + 0.5 * (rng.random() > 0.5))
    assert [res.reason for res in results] == ['poor_fit']
    assert results[0].fit.fit_percent < 90 and est.estimate is None


@pytest.mark.parametrize(
    'bad',
    [
        dict(kp=0.0),
        dict(sample_time=math.nan),
        dict(saturation=-1.0),
        dict(max_windows=0),
        dict(min_fit_percent=120.0),
        dict(window_length=1.0, min_window_length=2.0),
        dict(fit_step=0.1),
    ],
)
def test_invalid_configuration_is_a_clear_error(bad):
    with pytest.raises(ValueError):
        EstimatorConfig(**bad)


def test_parameter_defaults_are_the_config_defaults_and_the_yaml_file():
    from pathlib import Path

    import yaml

    defaults = {name: spec[0] for name, spec in PARAMETERS.items()}
    assert config_from_parameters(defaults) == EstimatorConfig()
    assert config_from_parameters(dict(defaults, saturation=0.0)).saturation is None
    for name, (default, _desc, low, high) in PARAMETERS.items():
        assert low is None or low <= default <= high, name
    from altitude_control.nodes.delay_estimator import SPEC

    path = Path(__file__).resolve().parent.parent / 'config' / 'delay_estimator.yaml'
    values = yaml.safe_load(path.read_text())['delay_estimator']['ros__parameters']
    assert values == SPEC.defaults()
    assert {name: SPEC[name].default for name in PARAMETERS} == {name: spec[0] for name, spec in PARAMETERS.items()}


def test_config_from_node_parameters_ignores_other_keys():
    cfg = EstimatorConfig.from_mapping({'kp': 2.0, 'window_length': 3.0, 'use_sim_time': True})
    assert cfg.kp == 2.0 and cfg.window_length == 3.0 and cfg.sample_time == TS


def test_fit_window_is_pure():
    t, r, z = continuous_record(0.3, 1.0, [1.0, 1.8], dwell=5.0)
    est = OnlineDelayEstimator()
    windows = []
    for row in zip(t, r, z):
        windows += est.add_setpoint(row[0], row[1]) + est.add_altitude(row[0], row[2])
    assert len(windows) == 1 and est.estimate is None and est.windows_fitted == 0
    a, b = fit_window(windows[0], est.config), fit_window(windows[0], est.config)
    assert a.fit.delay == b.fit.delay and a.accepted
    est.incorporate(a)
    assert est.estimate.delay == a.fit.delay and est.windows_fitted == 1

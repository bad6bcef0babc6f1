"""Delay fit of the saturated P loop (3.106): arrays, Tables 7.8–7.9, and a rosbag2 round trip."""

import json

import numpy as np
import pytest

from altitude_control.analysis.bags import read_altitude_bag, write_altitude_bag
from altitude_control.analysis.delay_fit import fit_delay, simulate_p_loop, step_segment
from altitude_control.metrics import step_metrics

TS = 0.065


@pytest.mark.parametrize('k,mo', [(5.0, 0.419), (5.6646, 2.300), (5.7, 2.429)])
def test_table_7_9_overshoot(k, mo):
    # converged (trapezoidal, 1 ms) overshoot; the table's Simulink solver differs by < 0.03 %
    t = np.arange(0, 7.0 + 1e-9, 0.005)
    z = simulate_p_loop(t, np.ones_like(t), 1.31, k * TS, 1.0, 1.0, step=0.001)
    m = step_metrics(t, z, 1.0, sample_time=TS)
    assert m['overshoot_percent'] == pytest.approx(mo, abs=0.03)
    assert m['peak_time'] == pytest.approx(2.08 if k > 5.5 else 2.34, abs=0.01)


def test_table_7_8_saturation_effect():
    t = np.arange(0, 7.0 + 1e-9, 0.005)
    sat = step_metrics(t, simulate_p_loop(t, np.ones_like(t), 3.0, 4 * TS, 1.0, 1.0, step=0.001), 1.0, sample_time=TS)
    assert sat['overshoot_percent'] == pytest.approx(9.42, abs=0.15)
    assert sat['peak_time'] == pytest.approx(1.56, abs=0.01)


def test_simulation_matches_exact_method_of_steps():
    from altitude_control.analysis.delay_fit import p_loop_step_exact

    t = np.arange(0, 7.0 + 1e-9, 0.005)
    for kp, td in ((1.31, 5 * TS), (3.0, 4 * TS)):
        exact = p_loop_step_exact(t, kp, td)
        assert np.max(np.abs(exact - simulate_p_loop(t, np.ones_like(t), kp, td, 1.0, None, step=0.001))) < 2e-6
    # Table 7.8, K_P = 1.31, T_d = 5 T_s, no saturation: 0.52 %, not the listed 0.44 %
    m = step_metrics(t, p_loop_step_exact(t, 1.31, 5 * TS), 1.0, sample_time=TS)
    assert m['overshoot_percent'] == pytest.approx(0.519, abs=0.002)


def test_simulation_converges():
    t = np.arange(0, 4.0 + 1e-9, 0.005)
    z = [simulate_p_loop(t, np.ones_like(t), 1.31, 0.37, 1.0, None, step=h) for h in (0.005, 0.0025, 0.00125, 0.0001)]
    e = [np.max(np.abs(zi - z[-1])) for zi in z[:-1]]
    assert e[0] < 1e-5 and e[0] / e[1] > 3.5 and e[1] / e[2] > 3.5  # second order, across the step


def test_experimental_method_reproduces_0_368_and_needs_lower_gain_for_t_p():
    from altitude_control.analysis.delay_fit import match_transient

    m = match_transient(2.3, 3.055, 1.31, step=0.004, duration=7.0)
    assert m.delay_from_overshoot == pytest.approx(0.368, abs=0.002)  # §7.3.1
    assert m.peak_time_at_that_delay == pytest.approx(2.08, abs=0.03)  # Table 7.9, not 3.055
    assert m.joint_success and m.joint_gain < 0.75 and m.joint_delay > 0.5


def _record(delay=0.37, gain=1.0, noise=0.003, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 6, TS)
    r = np.where(t >= 0.5, 1.0, 0.0)
    z = simulate_p_loop(t, r, 1.31, delay, gain, 1.0) + rng.normal(0, noise, len(t))
    return t, r, z


def test_fit_recovers_delay_and_gain_with_confidence():
    t, r, z = _record(0.37, 0.9)
    seg = step_segment(t, r, z)
    f = fit_delay(*seg, kp=1.31)
    assert f.success
    assert f.delay_ci95[0] < 0.37 < f.delay_ci95[1]
    assert f.gain_ci95[0] < 0.9 < f.gain_ci95[1]
    assert f.delay == pytest.approx(0.37, abs=0.02) and f.delay_std < 0.02
    assert f.fit_percent > 98


def test_bag_round_trip_with_namespace(tmp_path):
    t, r, z = _record(0.3, 1.0, seed=1)
    bag = write_altitude_bag(
        tmp_path / 'p_step', t, setpoint=r, altitude=z, command=1.31 * (r - z), namespace='/ardrone'
    )
    rec = read_altitude_bag(bag)
    assert rec.topics['altitude'] == '/ardrone/sonar_height'
    assert np.allclose(rec.series['altitude'][1], z)
    from altitude_control.analyze_cli import main
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(['delay', 'fit', str(bag), '--kp', '1.31', '--json']) == 0
    out = json.loads(buf.getvalue())
    assert out['delay_ci95'][0] < 0.3 < out['delay_ci95'][1]
    assert out['topics']['setpoint'] == '/ardrone/altitude_setpoint'


def test_missing_bag_is_a_clear_error(tmp_path, capsys):
    from altitude_control.analyze_cli import main

    assert main(['delay', 'fit', str(tmp_path / 'nope'), '--json']) == 2
    assert 'bag not found' in json.loads(capsys.readouterr().out)['error']


def test_corrupt_bag_and_missing_topics_are_clear_errors(tmp_path):
    bad = tmp_path / 'bad'
    bad.mkdir()
    (bad / 'metadata.yaml').write_text('junk')
    with pytest.raises(ValueError, match='cannot read bag'):
        read_altitude_bag(bad)
    t = np.arange(0, 1, 0.065)
    only_cmd = write_altitude_bag(tmp_path / 'cmd', t, command=np.zeros_like(t))
    rec = read_altitude_bag(only_cmd)
    with pytest.raises(ValueError, match='sonar_height'):
        rec.require('altitude')


def test_invalid_ranges_are_dropped_and_counted(tmp_path):
    t = np.arange(0, 1, 0.065)
    z = np.linspace(0, 1, len(t))
    z[3], z[5] = np.inf, np.nan  # REP 117: +inf no return, NaN invalid
    rec = read_altitude_bag(write_altitude_bag(tmp_path / 'r', t, altitude=z))
    assert rec.dropped['altitude'] == 2
    assert len(rec.series['altitude'][1]) == len(t) - 2

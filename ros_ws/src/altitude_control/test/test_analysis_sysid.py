"""System identification (§3.2.6) on data simulated with known parameters."""

import control
import numpy as np
import pytest
from quad_sim.altitude_plants import arx2, reduced_second_order

from altitude_control.analysis.sysid import fit_arx, fit_reduced, summarize_flights, t_interval

DT = 0.065


def _input(t, phase=0.0):
    return np.clip(np.sin(0.7 * t + phase) + 0.5 * np.sign(np.sin(0.23 * t + phase)), -1, 1)


def test_t_interval_reproduces_3_117_3_118():
    # (3.117)-(3.118): s = 0.6895, 0.0955 with N = 10 → ±0.4932, ±0.0683 (t_{9,95} = 2.262)
    from scipy import stats

    t = stats.t.ppf(0.975, 9)
    assert t == pytest.approx(2.262, abs=5e-4)
    assert t * 0.6895 / np.sqrt(10) == pytest.approx(0.4932, abs=1e-4)
    assert t * 0.0955 / np.sqrt(10) == pytest.approx(0.0683, abs=1e-4)
    r = t_interval([1.0, 2.0, 3.0])
    assert r['mean'] == 2.0 and r['std'] == 1.0 and r['dof'] == 2


def test_arx_recovers_3_112_from_noise_free_data():
    t = np.arange(0, 30, DT)
    u = _input(t)
    y = control.forced_response(arx2(DT), t, u).outputs
    m = fit_arx(u, y, DT)
    assert m.continuous_num == pytest.approx([1.091, 4.536], rel=2e-3)
    assert m.continuous_den == pytest.approx([1.0, 5.809, 0.01345], rel=2e-3)
    assert m.fit_percent > 99.9 and m.mse < 1e-12
    assert m.fpe == pytest.approx(m.mse * (1 + 4 / m.n_samples) / (1 - 4 / m.n_samples))


def test_arx_with_small_noise_reports_fit_fpe_mse():
    rng = np.random.default_rng(3)
    t = np.arange(0, 30, DT)
    u = _input(t)
    y = control.forced_response(arx2(DT), t, u).outputs + rng.normal(0, 2e-4, len(t))
    m = fit_arx(u, y, DT)
    assert m.continuous_den[1] == pytest.approx(5.809, rel=0.1)
    assert m.fit_percent > 99 and m.simulation_fit_percent > 95
    # equation error of white output noise: e = v_k + a1 v_{k-1} + a2 v_{k-2}
    assert m.mse == pytest.approx((1 + m.a[0] ** 2 + m.a[1] ** 2) * 4e-8, rel=0.25)
    assert m.fpe > m.mse


def test_reduced_model_intervals_cover_true_values():
    """Ten simulated flights with K_g, τ scattered around known means: the 95 % t-intervals of
    (3.117)-(3.118) contain the true means."""
    rng = np.random.default_rng(7)  # measurement noise
    pop = np.random.default_rng(2015)  # flight-to-flight parameter scatter
    kg_true, tau_true = 0.9451, 0.1304
    models = []
    for k in range(10):
        kg = kg_true + pop.normal(0, 0.1)
        tau = tau_true + pop.normal(0, 0.02)
        t = np.arange(0, 20, DT)
        u = _input(t, phase=k)
        y = control.forced_response(control.sample_system(reduced_second_order(kg, tau), DT), t, u).outputs
        y = y + rng.normal(0, 0.003, len(t))
        m = fit_reduced(u, y, DT)
        assert m.Kg == pytest.approx(kg, abs=0.02) and m.tau == pytest.approx(tau, abs=0.02)
        models.append(m)
    s = summarize_flights(models)
    lo, hi = s['Kg']['interval']
    assert lo < kg_true < hi
    lo, hi = s['tau']['interval']
    assert lo < tau_true < hi
    assert s['Kg']['n'] == 10 and s['Kg']['t'] == pytest.approx(2.262, abs=5e-4)


def test_bad_input():
    with pytest.raises(ValueError):
        fit_arx([1, 2, 3], [1, 2, 3], DT)
    with pytest.raises(ValueError):
        fit_reduced(np.ones(20), np.r_[np.ones(19), np.nan], DT)


def test_resample_of_irregular_commands_does_not_bias_the_lag():
    """Commands sent every 66 ms (not on the 65 ms grid) switch between grid points. Sampling the
    held command at the grid delays each switch by dt/2 on average, which the fit reads as a
    smaller τ; the interval mean used by `resample` keeps the estimate unbiased."""
    from quad_sim.altitude_plants import NOMINAL_KG, NOMINAL_TAU

    from altitude_control.analysis import sysid

    fine = 0.001
    t = np.arange(0.0, 10.0, fine)
    t_cmd = np.arange(0.0, 10.0, 0.066)
    u_cmd = np.where((np.arange(len(t_cmd)) // 14) % 2 == 0, 0.4, -0.4)
    held = u_cmd[np.clip(np.searchsorted(t_cmd, t, side='right') - 1, 0, None)]
    y = sysid.simulate_reduced(held, NOMINAL_KG, NOMINAL_TAU, fine, y0=1.0)
    t_y = np.arange(0.0, 10.0, 0.065) + 0.013  # the sonar's own schedule
    y_s = np.interp(t_y, t, y)
    _, u, yy = sysid.resample(t_cmd, u_cmd, t_y, y_s, 0.065)
    model = sysid.fit_reduced(u, yy, 0.065)
    assert model.Kg == pytest.approx(NOMINAL_KG, rel=0.02)
    assert model.tau == pytest.approx(NOMINAL_TAU, rel=0.05)
    # the naive alternative: the command in force at each grid point
    grid = t_y[0] + 0.065 * np.arange(len(u))
    naive = u_cmd[np.clip(np.searchsorted(t_cmd, grid, side='right') - 1, 0, None)]
    biased = sysid.fit_reduced(naive, yy, 0.065)
    assert biased.tau < 0.85 * NOMINAL_TAU

import math

import numpy as np
import pytest

from altitude_control.metrics import sample_grid, step_metrics


def second_order(t, zeta=0.5, wn=2.0):
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + phi)


def test_second_order_textbook_values():
    t = np.linspace(0, 15, 150001)
    y = second_order(t)
    m = step_metrics(t, y, 1.0)
    zeta, wn = 0.5, 2.0
    assert m['overshoot_percent'] == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert m['peak_time'] == pytest.approx(math.pi / (wn * math.sqrt(1 - zeta**2)), abs=1e-3)
    assert m['steady_state_error'] == pytest.approx(0.0, abs=1e-6)
    assert 1.5 < m['settling_time'] < 4.0 / (zeta * wn) + 0.5
    assert math.isnan(m['control_rms'])


def test_sampled_grid_and_control_rms():
    assert sample_grid(0, 4.94, 0.065)[-1] == pytest.approx(4.94)
    assert len(sample_grid(0, 4.94, 0.065)) == 77
    assert sample_grid(0, 4.94, 0.065)[43] == 43 * 0.065
    t = np.linspace(0, 2, 2001)
    m = step_metrics(t, 1 - np.exp(-3 * t), 1.0, u=np.full_like(t, 2.0), sample_time=0.065)
    assert m['control_rms'] == pytest.approx(2.0)
    assert m['peak_time'] == pytest.approx(30 * 0.065)  # the last sample of a monotone response
    assert m['overshoot_percent'] == 0


def test_never_settling_response_gives_nan_settling_time():
    t = np.linspace(0, 10, 1001)
    m = step_metrics(t, 1 + 0.5 * np.sin(3 * t), 1.0, initial_value=0.0)
    assert math.isnan(m['settling_time'])


def test_step_from_nonzero_altitude_and_downward_step():
    t = np.linspace(0, 10, 10001)
    up = step_metrics(t, 1 + second_order(t), 2.0)
    down = step_metrics(t, 2 - second_order(t), 1.0)
    assert up['overshoot_percent'] == pytest.approx(down['overshoot_percent'])
    assert up['rise_time'] == pytest.approx(down['rise_time'])


def test_bad_input():
    with pytest.raises(ValueError):
        step_metrics([0, 1], [0, 1, 2], 1)
    with pytest.raises(ValueError):
        step_metrics([0, 0], [0, 1], 1)
    with pytest.raises(ValueError):
        step_metrics([0, 1], [1, 1], 1)
    nan = step_metrics([0, 1, 2], [0, np.nan, 1], 1.0)
    assert math.isnan(nan['overshoot_percent'])

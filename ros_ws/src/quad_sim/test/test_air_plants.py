"""Linear altitude plants (3.89), (3.112), (3.115), (3.116), (3.122) as python-control objects."""

import control
import numpy as np
import pytest

from quad_sim import altitude_plants as plants
from quad_sim.quadrotor import PRESETS


def test_constants_of_the_contract():
    assert plants.NOMINAL_KG == 0.9451 and plants.NOMINAL_TAU == 0.1304
    assert plants.ARDRONE_SAMPLE_TIME == 0.065 and plants.ARDRONE_LOOP_DELAY == 0.37


def test_double_integrator_default_is_ardrone2():
    sys = plants.double_integrator()
    assert isinstance(sys, control.StateSpace)
    assert float(sys.B[1, 0]) == pytest.approx(0.1224, abs=5e-5)
    assert np.allclose(control.poles(sys), 0.0)
    assert np.linalg.matrix_rank(control.ctrb(sys.A, sys.B)) == 2  # (3.92)
    assert np.allclose(control.obsv(sys.A, sys.C), np.eye(2))  # (3.93)
    heavy = plants.double_integrator(PRESETS['dissertation_sim'])
    assert float(heavy.B[1, 0]) < float(sys.B[1, 0])


def test_reduced_second_order_3_116_and_motor_lag_3_115():
    g = plants.reduced_second_order()
    assert isinstance(g, control.TransferFunction)
    assert np.allclose(sorted(np.real(control.poles(g))), [-1 / 0.1304, 0.0])
    # the dissertation's state-space of (3.119): poles 0 and -7.6687, C = [0, 7.2477]
    assert -1 / 0.1304 == pytest.approx(-7.6687, abs=1e-4)
    assert 0.9451 / 0.1304 == pytest.approx(7.2477, abs=1e-4)
    lag = plants.motor_lag()
    assert control.dcgain(lag) == pytest.approx(0.9451)
    series = lag * control.tf([1], [1, 0])
    t = np.linspace(0, 5, 501)
    assert np.allclose(control.step_response(series, t).outputs, control.step_response(g, t).outputs)


def test_first_order_delay_3_122():
    g = plants.first_order_delay(0.9451)
    assert np.allclose(control.poles(g), [0.0])
    t = np.linspace(0, 2, 201)
    y = control.step_response(g, t).outputs
    assert np.allclose(y, 0.9451 * t, atol=1e-9)


def test_arx2_3_112_continuous_and_sampled():
    c = plants.arx2(dt=0)
    assert c.dt == 0
    assert np.allclose(sorted(np.real(control.poles(c))), [-5.8069, -0.0023], atol=1e-3)
    d = plants.arx2()
    assert d.dt == pytest.approx(0.065)
    t = np.arange(0, 3.0 + 1e-9, 0.065)
    yd = control.step_response(d, t).outputs
    yc = control.step_response(c, t).outputs
    assert np.allclose(yd, yc, atol=1e-6)  # ZOH equivalent agrees at the samples
    with pytest.raises(ValueError):
        plants.arx2(dt=-1)


def test_bad_parameters_raise():
    with pytest.raises(ValueError):
        plants.reduced_second_order(Kg=0.0)
    with pytest.raises(ValueError):
        plants.motor_lag(tau=-1.0)

"""Unit behaviour of the controllers: laws, filters, saturation, anti-windup, reset, bad input."""

import math

import numpy as np
import pytest
from scipy import signal

from altitude_control import closed_loop, controllers as c, design
from altitude_control import node_defaults as nd
from altitude_control.filters import high_pass_filter, reference_model, sensitivity_filter


def test_high_pass_filter_is_a_band_limited_derivative():
    hpf = high_pass_filter(38.0, 1.0, 0.065)
    # steady state of a constant altitude: zero output
    hpf.reset(1.7)
    assert hpf(1.7) == pytest.approx(0.0, abs=1e-12)
    # a ramp of slope 0.5 m/s is estimated as 0.5 m/s after the filter transient
    hpf.reset(0.0)
    out = [hpf(0.5 * k * 0.065) for k in range(200)]
    assert out[-1] == pytest.approx(0.5, rel=1e-6)
    # frequency response of the Tustin filter: |H| ≈ ω well below ω_f, H(0) = 0, poles at −ω_f
    b = [hpf.b0, hpf.b1, hpf.b2]
    a = [1.0, hpf.a1, hpf.a2]
    w, h = signal.freqz(b, a, worN=[0.0, 0.5 * 0.065, 2.0 * 0.065])
    assert abs(h[0]) == pytest.approx(0.0, abs=1e-12)
    assert abs(h[1]) == pytest.approx(0.5, rel=0.02)
    assert abs(h[2]) == pytest.approx(2.0, rel=0.03)
    # stable at any ω_f, including ω_f beyond the Nyquist frequency π/Ts
    for wf in (5, 38, 70, 100, 500):
        f = high_pass_filter(wf, 1.0, 0.065)
        assert np.all(np.abs(np.roots([1.0, f.a1, f.a2])) < 1.0)


def test_reference_model_and_sensitivity_filter_have_unit_dc_gain():
    for f in (reference_model(3.64, 0.93, 0.065), sensitivity_filter(3.64, 0.93, 0.065)):
        f.reset(0.0)
        for _ in range(400):
            y = f(2.0)
        assert y == pytest.approx(2.0, rel=1e-9)


def test_p_pv_pd_laws():
    p = c.PController(kp=1.31)
    assert p.update(0.2, 1.0) == pytest.approx(1.31 * 0.8)
    pv = c.PVController(kp=2.0, kv=0.3)
    pv.reset(0.5)
    assert pv.update(0.5, 1.5, velocity=0.2) == pytest.approx(2.0 - 0.06)
    pv_est = c.PVController(kp=2.0, kv=0.3, use_measured_velocity=False)
    pv_est.reset(0.5)
    assert pv_est.update(0.5, 1.5, velocity=5.0) == pytest.approx(2.0)  # velocity estimated, not taken
    pd = c.PDController(kp=2.0, kd=0.3)
    pd.reset(0.0, 0.0)
    kick = pd.update(0.0, 1.0, velocity=0.0)
    assert kick > 2.0  # the setpoint step passes through the derivative: numerator dynamics
    for _ in range(300):
        u = pd.update(0.0, 1.0, velocity=0.0)
    assert u == pytest.approx(2.0, rel=1e-6)


def test_saturation_and_signals():
    pv = c.PVController(kp=40.0, kv=1.0, output_limit=1.0)
    assert pv.update(0.0, 1.0, 0.0) == 1.0
    assert pv.signals.saturated and pv.signals.unsaturated == pytest.approx(40.0)
    assert pv.update(2.0, 1.0, 0.0) == -1.0


def test_mrac_update_directions_and_anti_windup():
    m = c.MRACController(gamma=1.0, natural_frequency=3.64, damping=0.93, output_limit=None)
    m.reset(0.0, 0.0)
    for _ in range(50):  # plant stuck below the model: θ1 grows (more feed-forward)
        m.update(0.0, 1.0)
    assert m.theta[0] > 0.0
    assert m.signals.model_output > 0.5 and m.signals.theta1 == m.theta[0]
    frozen = c.MRACController(gamma=1.0, output_limit=1e-3)
    frozen.reset(0.0, 0.0)
    for _ in range(200):
        frozen.update(0.0, 1.0)
    assert frozen.signals.saturated
    th = frozen.theta
    for _ in range(50):  # saturated high: adaptation that would raise u further is suspended
        frozen.update(0.0, 1.0)
    assert frozen.theta == th


def test_reset_is_bumpless_and_restores_the_initial_parameters():
    ctl = c.PVMRACController(kp=2.0, kv=0.3, gamma=0.5)
    ctl.reset(1.0, 1.0)
    u0 = ctl.update(1.0, 1.0)
    assert u0 == pytest.approx(0.0, abs=1e-12)  # at rest at the setpoint: no kick, no model error
    for _ in range(20):
        ctl.update(0.3, 1.5)
    assert ctl.theta != (0.0, 0.0)
    ctl.reset(1.2, 1.2)
    assert ctl.theta == (0.0, 0.0)
    assert ctl.update(1.2, 1.2) == pytest.approx(0.0, abs=1e-12)


def test_bad_input_is_rejected_with_a_clear_error():
    ctl = c.PVController()
    with pytest.raises(ValueError, match='measurement'):
        ctl.update(math.nan, 1.0)
    with pytest.raises(ValueError, match='setpoint'):
        ctl.update(1.0, math.inf)
    with pytest.raises(ValueError):
        c.PVController(sample_time=0.0)
    with pytest.raises(ValueError):
        c.MRACController(gamma=-1.0)
    with pytest.raises(ValueError, match='unknown controller'):
        nd.controller_from_parameters({'controller': 'pid'})
    assert set(c.CONTROLLER_TYPES) == set(c.CONTROLLER_CLASSES)


def test_sampled_pv_at_a_fine_sample_time_reproduces_the_continuous_design():
    plant = design.plant_model('white_box')
    K = design.pole_placement_gains(plant, [-1.5 + 1.2j, -1.5 - 1.2j])
    ctl = c.PVController.from_state_feedback(K, sample_time=0.001)
    res = closed_loop.simulate(ctl, plant, substeps=1)
    m = res.metrics(sample_time=0.065)
    assert m['overshoot_percent'] == pytest.approx(1.97, abs=0.01)
    assert m['settling_time'] == pytest.approx(1.88, abs=0.01)
    assert m['control_rms'] == pytest.approx(5.54, abs=0.01)
    # at the AR.Drone's 65 ms the sampled loop is still close to the design
    ctl65 = c.PVController.from_state_feedback(K)
    m65 = closed_loop.simulate(ctl65, plant).metrics()
    assert m65['overshoot_percent'] == pytest.approx(1.97, abs=0.3)

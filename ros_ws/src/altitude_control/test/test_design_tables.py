"""Tables 7.3–7.6: pole placement and LQR gains and transient metrics of the white-box model."""

import math

import numpy as np
import pytest

from altitude_control import design, reproduce

TABLES = {
    '7.3': reproduce.table_7_3,
    '7.4': reproduce.table_7_4,
    '7.5': reproduce.table_7_5,
    '7.6': reproduce.table_7_6,
}


@pytest.fixture(scope='module')
def tables():
    return {key: fn() for key, fn in TABLES.items()}


def test_white_box_model_gain_is_4_sqrt_ga_over_m():
    plant = design.plant_model('white_box')
    assert float(plant.B[1, 0]) == pytest.approx(4 * math.sqrt(9.81 * 4.3248e-5 / 0.453))
    assert float(plant.B[1, 0]) == pytest.approx(0.12241, abs=1e-5)


@pytest.mark.parametrize('key', list(TABLES))
def test_gains_match_every_printed_two_decimal_value(tables, key):
    for row in tables[key]:
        assert tuple(round(k, 2) for k in row.K) == row.K_paper, row.label


@pytest.mark.parametrize('key', list(TABLES))
def test_transient_metrics_match_the_table(tables, key):
    for row in tables[key]:
        ours, paper = row.ours, row.paper
        assert ours['overshoot_percent'] == pytest.approx(paper['overshoot_percent'], abs=0.0051), row.label
        assert ours['settling_time'] == pytest.approx(paper['settling_time'], abs=0.0051), row.label
        assert ours['control_rms'] == pytest.approx(paper['control_rms'], abs=0.0051), row.label
        # peak times are samples k*0.065 s; the dissertation rounds x.xx5 upwards
        assert ours['peak_time'] == pytest.approx(paper['peak_time'], abs=0.0051), row.label
        assert round(ours['peak_time'] / 0.065, 6) == round(ours['peak_time'] / 0.065)
        ess_paper = paper['steady_state_error']
        if ess_paper == 0.004:  # printed with one significant digit (Table 7.5, mu = 50)
            assert ours['steady_state_error'] == pytest.approx(0.0035, abs=5e-5)
            assert 'ess_one_digit' in row.notes
        else:  # three significant digits, with sign
            assert ours['steady_state_error'] == pytest.approx(ess_paper, rel=6e-3), row.label


def test_half_sample_peak_time_is_explained(tables):
    mu100 = tables['7.5'][1]
    assert mu100.ours['peak_time'] == pytest.approx(43 * 0.065)  # printed as 2.80
    assert 'peak_time_half_sample' in mu100.notes


def test_pole_placement_places_the_poles_and_acker_equals_place():
    plant = design.plant_model('white_box')
    poles = [-1.5 + 1.2j, -1.5 - 1.2j]
    K = design.pole_placement_gains(plant, poles)
    np.testing.assert_allclose(
        sorted(design.closed_loop_poles(plant, K), key=lambda p: p.imag), sorted(poles, key=lambda p: p.imag), atol=1e-9
    )
    np.testing.assert_allclose(
        design.pole_placement_gains(plant, [-2.0, -3.0], 'place'),
        design.pole_placement_gains(plant, [-2.0, -3.0], 'acker'),
    )


def test_lqr_weight_forms():
    np.testing.assert_array_equal(design.lqr_weights(5, '3.94'), np.diag([5, 0]))
    np.testing.assert_array_equal(design.lqr_weights(5, '3.95'), np.diag([5, 1]))
    np.testing.assert_array_equal(design.lqr_weights(5, '3.96'), np.diag([10, 5]))
    np.testing.assert_array_equal(design.lqr_weights(50, '3.97', nv=7), np.diag([350, 50]))
    with pytest.raises(ValueError):
        design.lqr_weights(0.5)
    with pytest.raises(ValueError):
        design.lqr_weights(2, '3.99')


def test_lqr_double_integrator_closed_form():
    """k1 = sqrt(q1/r), k2 = sqrt((q2 + 2 sqrt(q1 r)/b)/r) for A = [[0,1],[0,0]], B = [0, b]."""
    plant = design.plant_model('white_box')
    b = float(plant.B[1, 0])
    K, poles = design.lqr_gains(plant, [350, 50], 1.0)
    assert K[0] == pytest.approx(math.sqrt(350))
    assert K[1] == pytest.approx(math.sqrt(50 + 2 * math.sqrt(350) / b))
    assert np.all(np.real(poles) < 0)


def test_bad_design_input_is_rejected():
    plant = design.plant_model('white_box')
    with pytest.raises(ValueError):
        design.pole_placement_gains(plant, [-1 + 1j, -2])  # not a conjugate pair
    with pytest.raises(ValueError):
        design.pole_placement_gains(plant, [-1])
    with pytest.raises(ValueError):
        design.lqr_gains(plant, [1, 1], 0.0)
    with pytest.raises(ValueError):
        design.plant_model('nope')


def test_design_models_come_from_quad_sim():
    from quad_sim import altitude_plants

    reduced = design.plant_model('reduced')
    # (z, ż) coordinates of Kg/(τ s² + s): ż' = −ż/τ + Kg/τ u
    assert float(reduced.A[1, 1]) == pytest.approx(-1 / altitude_plants.NOMINAL_TAU)
    assert float(reduced.B[1, 0]) == pytest.approx(altitude_plants.NOMINAL_KG / altitude_plants.NOMINAL_TAU)
    bb = design.plant_model('black_box')
    np.testing.assert_allclose(sorted(np.linalg.eigvals(bb.A).real), [-5.8067, -0.0023], atol=1e-3)


def test_p_and_pv_pole_placement_on_the_drone_models():
    """P on K/s places the single pole −K_p K; PV on Kg/(τs²+s) has no numerator dynamics."""
    import control

    K = design.pole_placement_gains(design.plant_model('first_order'), [-1.31])
    assert K == pytest.approx([1.31])
    reduced = design.plant_model('reduced')
    K = design.pole_placement_gains(reduced, [-3 + 2j, -3 - 2j])
    cl = control.ss2tf(design.closed_loop(reduced, K)[0, 0])
    assert len(control.zeros(cl)) == 0  # PV: no zero
    np.testing.assert_allclose(sorted(control.poles(cl), key=np.imag), [-3 - 2j, -3 + 2j], atol=1e-9)
    # the same gains as a PD (u = Kp e + Kd ė) put the zero −Kp/Kd into the closed loop
    kg, tau = 0.9451, 0.1304
    kp, kd = K
    pd = control.feedback(control.tf([kd, kp], [1]) * control.tf([kg], [tau, 1, 0]), 1)
    assert control.zeros(pd) == pytest.approx([-kp / kd])
    np.testing.assert_allclose(sorted(control.poles(pd), key=np.imag), [-3 - 2j, -3 + 2j], atol=1e-9)

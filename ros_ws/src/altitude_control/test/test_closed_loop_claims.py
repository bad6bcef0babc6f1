"""The dissertation's closed-loop claims (§7.2.3, §7.4.1, §7.5) against sampled-data simulation."""

import math

import numpy as np
import pytest

from altitude_control import closed_loop, controllers as c, design, reproduce

WHITE_BOX_LIMIT = 50.0  # Δω saturation, rad/s (§3.2.3.5.4)
#: Reference model for the white-box MRAC: the poles of the PD design −1.5 ± 1.2j (Table 7.3).
WB_WN = math.hypot(1.5, 1.2)
WB_ZETA = 1.5 / WB_WN
WB_PD = dict(kp=30.14, kd=24.51)


def white_box_pd_mrac(gamma: float) -> c.PDMRACController:
    """The white-box PD (HPF ω_f = 100 rad/s on the measured altitude) + MRAC of Figures 7.11–7.13."""
    return c.PDMRACController(
        **WB_PD,
        gamma=gamma,
        natural_frequency=WB_WN,
        damping=WB_ZETA,
        output_limit=WHITE_BOX_LIMIT,
        filter_frequency=100.0,
        use_measured_velocity=False,
    )


@pytest.mark.parametrize('gamma', [100, 1250, 4210, 15000])
def test_mrac_alone_does_not_stabilise_the_double_integrator(gamma):
    """Figure 7.10: u = θ1 r − θ2 y has no damping term, whatever θ does."""
    ctl = c.MRACController(gamma=gamma, natural_frequency=WB_WN, damping=WB_ZETA, output_limit=WHITE_BOX_LIMIT)
    res = closed_loop.simulate(ctl, design.plant_model('white_box'), duration=10.0)
    assert not res.is_stable()
    assert res.oscillation_amplitude() > 1.0


def test_pd_mrac_stabilises_the_double_integrator():
    """Figures 7.11–7.13: the PD (HPF ω_f = 100 rad/s) + MRAC settles, with the MRAC adapting."""
    ctl = white_box_pd_mrac(gamma=10.0)
    res = closed_loop.simulate(ctl, design.plant_model('white_box'), duration=10.0)
    assert res.is_stable(tolerance=0.01)
    m = res.metrics(window=4.94)
    assert m['overshoot_percent'] < 3.0 and m['settling_time'] < 3.0  # the §3.2.3.4 specification
    assert abs(res.theta[-1][1]) > 1e-3  # the adaptation is active


def test_pd_mrac_at_the_gammas_of_table_7_7_diverges_here():
    """Contradiction pinned: Table 7.7 reports a settled PD-MRAC for 1250 ≲ γ ≲ 4210. With the
    MIT rule (3.105) as printed, the additive PD-MRAC is stable here only for γ ≲ 30 (at
    Ts = 0.065 s); at γ = 1250 θ grows to a few hundred and the loop oscillates."""
    ctl = white_box_pd_mrac(gamma=1250.0)
    res = closed_loop.simulate(ctl, design.plant_model('white_box'), duration=10.0)
    assert not res.is_stable()
    assert np.nanmax(np.abs(res.theta)) > 100


@pytest.fixture(scope='module')
def hpf_tables():
    return {'7.12': reproduce.table_7_12(), '7.13': reproduce.table_7_13()}


@pytest.mark.parametrize('key', ['7.12', '7.13'])
def test_pv_with_hpf_reproduces_tables_7_12_and_7_13(hpf_tables, key):
    for row in hpf_tables[key]:
        if 'hpf_wf70' in row.notes:
            continue
        assert row.ours['overshoot_percent'] == pytest.approx(row.paper['overshoot_percent'], abs=0.25), row.label
        assert row.ours['peak_time'] == pytest.approx(row.paper['peak_time'], abs=0.075), row.label
        assert row.ours['settling_time'] == pytest.approx(row.paper['settling_time'], abs=0.05), row.label


def test_hpf_behaves_as_described(hpf_tables):
    """§7.4.1: small ω_f oscillates (large Mo, slow), ω_f = 38 is the best of the table."""
    rows = {r.label: r.ours for r in hpf_tables['7.12']}
    assert rows['wf=5']['overshoot_percent'] > 3 and rows['wf=5']['settling_time'] > 4
    assert rows['wf=38']['settling_time'] == min(r['settling_time'] for r in rows.values())
    # ω_f = 70: the dissertation's distortion (15 % overshoot) was its solver; the Tustin filter is fine
    assert rows['wf=70']['overshoot_percent'] < 1.0
    assert rows['wf=70']['settling_time'] == pytest.approx(rows['wf=38']['settling_time'], abs=0.05)
    kv = {r.label: r.ours for r in hpf_tables['7.13']}
    assert kv['Kv=0.0']['overshoot_percent'] > 10 > kv['Kv=0.3']['overshoot_percent'] * 10  # K_v damps


@pytest.mark.parametrize('delay', [0.0, 0.37])
def test_pv_mrac_with_the_conclusions_tuning_does_not_settle_here(delay):
    """Contradiction pinned (Table 7.15): with γ = 0.01, K_p = 40, K_v = 1 the MRAC contributes
    nothing (θ ≈ 1e-4) and K_p = 40 with ±1 m/s keeps oscillating, like the PV alone."""
    res = reproduce.pv_mrac_black_box(delay, duration=20.0)
    pv = reproduce.pv_mrac_black_box(delay, duration=20.0, adaptive=False)
    assert not res.is_stable()
    assert np.nanmax(np.abs(res.theta)) < 2e-3
    assert res.oscillation_amplitude() == pytest.approx(pv.oscillation_amplitude(), rel=0.05)
    if delay:
        assert res.oscillation_amplitude() > 0.3  # a limit cycle of ±0.3 m around the setpoint


def test_pv_alone_with_the_pv_mrac_gains_does_not_stabilise_with_the_delay():
    """Figure 7.35: the PV with the PV-MRAC's gains (K_p = 40, K_v = 1) oscillates on the drone."""
    res = reproduce.pv_mrac_black_box(0.37, duration=20.0, adaptive=False)
    assert not res.is_stable()
    assert res.oscillation_amplitude() > 0.3


@pytest.mark.parametrize('plant', ['black_box', 'reduced'])
@pytest.mark.parametrize('delay', [0.0, 0.37])
def test_pv_mrac_with_the_pv_gains_of_7_4_1_stabilises_the_black_box_models(plant, delay):
    res = reproduce.pv_mrac_black_box(delay, duration=15.0, plant=plant, **reproduce.PV_GAINS_7_4_1)
    assert res.is_stable(tolerance=0.01)
    m = res.metrics()
    assert m['overshoot_percent'] < 15.0 and abs(m['steady_state_error']) < 0.01


@pytest.mark.parametrize('delay', [0.0, 0.37])
def test_table_7_15_settling_time_with_the_pv_gains(delay):
    rows = {r.label: r for r in reproduce.table_7_15()}
    row = rows[f'Kp=2,Kv=0.3 Td={delay}']
    assert row.ours['overshoot_percent'] < 1.0 and row.paper['overshoot_percent'] < 1.0
    assert row.ours['settling_time'] == pytest.approx(row.paper['settling_time'], abs=0.4)
    assert row.ours['control_rms'] == pytest.approx(row.paper['control_rms'], abs=0.1)


@pytest.mark.parametrize('kind', c.CONTROLLER_TYPES)
def test_every_node_default_flies_the_drone_models_with_the_delay(kind):
    """The node's defaults (config) settle every drone model with Td = 0.37 s and ±1 m/s."""
    from altitude_control.node_defaults import controller_from_parameters, DEFAULTS

    for plant in ('first_order', 'reduced', 'black_box'):
        ctl = controller_from_parameters(dict(DEFAULTS, controller=kind))
        res = closed_loop.simulate(ctl, design.plant_model(plant), duration=15.0, delay=0.37, velocity_feedback=False)
        assert res.is_stable(tolerance=0.02), (kind, plant)


def test_table_7_7_recomputed_shows_the_contradiction():
    rows = {r.label: r for r in reproduce.table_7_7()}
    assert set(rows) == {f'gamma={g}' for g in reproduce.TABLE_7_7}
    for g in (1250, 3000, 4210, 15000):
        ours = rows[f'gamma={g}'].ours
        assert math.isnan(ours['settling_time']) and ours['overshoot_percent'] > 50  # paper: settles, Mo < 3.4 %
    assert 'pd_mrac_gamma' in rows['gamma=1250'].notes

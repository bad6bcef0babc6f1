"""PIV and L1 (issue: altitude control that rejects a payload under 0.37 s delay): the control
laws, their registration, their margins by the DDE roots and by simulation, and payload rejection
on quad_sim's nonlinear AR.Drone."""

import inspect
import json
import math

import numpy as np
import pytest
from quad_sim.drone_sim import DroneSimulator

from altitude_control import analyze_cli, controllers as c
from altitude_control.analysis import margins
from altitude_control.node_defaults import PARAMETERS, controller_from_parameters
from robot_common.ardrone_interface import FlightState


def test_one_registry_builds_every_controller_from_the_node_parameters():
    assert set(c.CONTROLLER_TYPES) == set(c.CONTROLLER_CLASSES)
    assert {'piv', 'l1'} <= set(c.CONTROLLER_TYPES)
    for kind in c.CONTROLLER_TYPES:
        ctl = controller_from_parameters({'controller': kind})
        assert isinstance(ctl, c.CONTROLLER_CLASSES[kind]) and ctl.kind == kind
    with pytest.raises(ValueError, match='unknown controller'):
        controller_from_parameters({'controller': 'pid'})


@pytest.mark.parametrize(
    'cls,prefix',
    [
        (c.PVController, 'pv'),
        (c.PDController, 'pd'),
        (c.PController, 'p'),
        (c.PVMRACController, 'pv_mrac'),
        (c.PDMRACController, 'pd_mrac'),
        (c.PIVController, 'piv'),
        (c.L1Controller, 'l1'),
    ],
)
def test_class_defaults_are_the_node_defaults(cls, prefix):
    """One set of default gains: a controller built without arguments has the node's gains."""
    built = cls()
    named = controller_from_parameters({'controller': prefix})
    assert built.gains == pytest.approx(named.gains)
    for name, param in inspect.signature(cls.__init__).parameters.items():
        if f'{prefix}.{name}' in PARAMETERS:
            assert param.default is None, (cls, name)  # no second copy of the number


def test_piv_integrates_and_winds_up_only_within_the_saturation():
    ctl = c.PIVController(kp=2.0, ki=1.0, kv=0.5, output_limit=1.0)
    ctl.reset(0.0, 0.0)
    for _ in range(200):  # far below the setpoint: saturated high for 13 s
        assert ctl.update(0.0, 5.0, 0.0) == 1.0
    assert ctl.signals.saturated and ctl.signals.integrator == 0.0  # conditional integration
    ctl.reset(1.0, 1.0)
    for _ in range(100):  # small error, unsaturated: integrates e dt
        ctl.update(0.9, 1.0, 0.0)
    assert ctl.signals.integrator == pytest.approx(100 * 0.065 * 0.1)
    assert not ctl.signals.saturated and math.isnan(ctl.signals.sigma_hat)


def test_l1_starts_as_its_pv_baseline_and_keeps_its_estimates_in_the_bounds():
    l1 = c.L1Controller(output_limit=1.0)
    pv = c.PVController(kp=l1.kp, kv=l1.kv, output_limit=1.0)
    for ctl in (l1, pv):
        ctl.reset(1.0, 1.0)
    assert l1.update(0.9, 1.2, 0.1) == pytest.approx(pv.update(0.9, 1.2, 0.1))  # bumpless
    lo, hi = l1.omega_bounds
    rng = np.random.default_rng(3)
    for _ in range(2000):  # hostile measurements: estimates stay projected
        l1.update(float(rng.uniform(-50, 50)), 1.0, float(rng.uniform(-100, 100)))
        s = l1.signals
        assert lo <= s.omega_hat <= hi and abs(s.sigma_hat) <= l1.sigma_max
        assert math.isfinite(s.prediction_error) and abs(s.control) <= 1.0
    with pytest.raises(ValueError, match='enclose'):
        c.L1Controller(omega_bounds=(1.0, 2.0))


def _payload_flight(kind: str, payload: float = 0.1, t_step: float = 12.0, t_end: float = 24.0) -> dict:
    """quad_sim's nonlinear AR.Drone, 0.37 s actuator delay, hover at 1 m, payload step at t_step."""
    sim = DroneSimulator(preset='ardrone2', model='nonlinear', actuator_delay=0.37)
    sim.takeoff()
    while sim.flight_state != FlightState.HOVERING:
        sim.advance(0.01)
        assert sim.time < 10.0
    ctl = controller_from_parameters({'controller': kind})
    ctl.reset(sim.observation().sonar_altitude, 1.0)
    t, err = [], []
    start = sim.time
    while sim.time - start < t_end:
        if sim.time - start >= t_step and sim.payload_mass == 0.0:
            sim.set_payload(payload)
        y = sim.observation().sonar_altitude
        sim.set_command(vertical_speed=ctl.update(y, 1.0))
        t.append(sim.time - start)
        err.append(1.0 - y)
        sim.advance(ctl.sample_time)
    t, err = np.array(t), np.array(err)
    window = (t >= t_step + 8.0) & (t <= t_step + 10.0)
    return {'sag': float(err[t >= t_step].max()), 'mean': float(err[window].mean()), 'std': float(err[window].std())}


def test_piv_and_l1_remove_the_payload_offset_that_pv_keeps():
    r = {kind: _payload_flight(kind) for kind in ('pv', 'piv', 'l1')}
    print({k: {n: round(v, 4) for n, v in x.items()} for k, x in r.items()})
    assert r['pv']['mean'] == pytest.approx(0.149, abs=0.01)  # PV's standing offset per 100 g
    for kind in ('piv', 'l1'):
        assert abs(r[kind]['mean']) < 0.01 and r[kind]['std'] < 0.01, (kind, r[kind])
        assert r[kind]['sag'] < r['pv']['sag'] - 0.01, (kind, r[kind]['sag'], r['pv']['sag'])


def test_dde_delay_margin_of_pv_is_its_phase_margin_over_the_crossover():
    """Cross-check of the DDE loop assembly: PV (HPF velocity) on the reduced model, the margin
    from the frequency response L(jω) = C(jω) P(jω) (one gain crossover) equals the DDE's."""
    ctl = controller_from_parameters({'controller': 'pv'})
    w = np.linspace(0.05, 30.0, 300001)
    s = 1j * w
    wf, xi = ctl.filter_frequency, ctl.filter_damping
    hpf = wf * wf * s / (s * s + 2 * xi * wf * s + wf * wf)
    loop = (ctl.kp + ctl.kv * hpf) * 0.9451 / (0.1304 * s * s + s)
    i = int(np.argmin(np.abs(np.abs(loop) - 1.0)))
    phase_margin = math.pi + np.angle(loop[i])
    t_dde, omega = margins.dde_delay_margin(ctl, 'reduced', tol=1e-4)
    assert t_dde == pytest.approx(phase_margin / w[i], abs=2e-3)
    assert omega == pytest.approx(w[i], rel=1e-2)


@pytest.mark.slow  # ~30 s: the margin scans and the gain-margin bisections
def test_l1_delay_margin_on_the_black_box_model_by_dde_and_by_simulation():
    """The issue's bar: L1 with its defaults tolerates >= 0.48 s (30 % above the AR.Drone's
    0.37 s) on the black-box model (3.112); the sampled loop decays at 0.9 times the margin and grows
    at 1.1 times it (small signal: 1 mm step, no saturation; the DDE counts the zero-order hold as
    T_s/2 of delay, which is within a few per cent of the sampled loop)."""
    ctl = controller_from_parameters({'controller': 'l1'})
    m = margins.controller_margins(ctl, 'black_box')
    assert m.delay_margin >= 0.48
    # stable down to a vanishing plant gain; up only to +16 % (the small-signal loop, ω̂ = ω_0)
    assert m.gain_margin_low == 0.0 and 1.1 < m.gain_margin_high < 1.3
    below, above = margins.confirm_delay_margin({'controller': 'l1'}, 'black_box', m.delay_margin)
    assert below < 0.5 and above > 1.5, (m.delay_margin, below, above)


def test_margins_subcommand_prints_one_json_object(capsys):
    assert analyze_cli.main(['margins', '--controllers', 'pv,piv', '--plants', 'reduced', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    rows = {r['controller']: r for r in out['margins']}
    assert set(rows) == {'pv', 'piv'} and all(r['plant'] == 'reduced' for r in rows.values())
    assert 0.37 < rows['piv']['delay_margin'] < 2.0 and rows['pv']['delay_margin'] > 0.37
    assert rows['pv']['gain_margin_high'] > 1.0


def test_margins_subcommand_rejects_unknown_names(capsys):
    with pytest.raises(SystemExit) as exc:
        analyze_cli.main(['margins', '--controllers', 'pid'])
    assert exc.value.code == 2 and 'unknown controller' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        analyze_cli.main(['margins', '-p', 'nonsense=1'])
    assert exc.value.code == 2 and 'node parameter' in capsys.readouterr().err


@pytest.mark.parametrize('kind', ['piv', 'l1'])
def test_altitude_design_simulates_piv_and_l1_like_the_others(capsys, kind):
    from altitude_control import design_cli

    assert (
        design_cli.main(
            ['simulate', '--controller', kind, '--plant', 'black_box', '--delay', '0.37', '--duration', '30', '--json']
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out['controller'] == kind and out['settled'] and abs(out['steady_state_error']) < 0.01
    assert all(p[0] < 0 for p in out['closed_loop_poles'])  # the delay-free linearised loop

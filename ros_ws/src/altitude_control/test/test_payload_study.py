"""Payload study (§5.6.2 / §7.7.2), reduced form: PV keeps an offset, PV-MRAC removes it."""

import json
import math

import pytest

from altitude_control import design_cli
from altitude_control.payload_study import nominal_step_metrics, payload_study
from quad_sim.altitude_plants import NOMINAL_KG, NOMINAL_TAU


@pytest.fixture(scope='module')
def study():
    return payload_study(masses=(0.0, 0.1), plant='reduced2', duration=20.0, payload_time=6.0,
                         overrides={'pv_mrac': {'pv_mrac.gamma': 0.5}})


def test_pv_keeps_the_offset_of_a_fixed_gain_loop(study):
    runs, bounds, _ = study
    pv = runs['pv'][1]
    # steady state of Kg (u + d) = 0 with d = −τ g Δm/(m Kg): u = −d, e = u / K_p
    expected = NOMINAL_TAU * 9.81 * 0.1 / (0.453 * NOMINAL_KG) / 2.0
    assert pv.final_error == pytest.approx(-expected, rel=0.01)
    assert pv.stable and not pv.on_target and math.isnan(pv.recovery_time)
    assert bounds['pv'] == {'stable': 0.1, 'on_target': 0.0}


def test_pv_mrac_adapts_the_offset_away(study):
    runs, bounds, results = study
    mrac = runs['pv_mrac'][1]
    assert mrac.on_target and abs(mrac.final_error) < 1e-3 and 0 < mrac.recovery_time < 6.0
    assert mrac.sag == pytest.approx(runs['pv'][1].sag, abs=0.02)  # same first reaction
    assert bounds['pv_mrac']['on_target'] == 0.1
    m = nominal_step_metrics(results['pv_mrac'], 0, 1.0, 6.0)
    assert m['settling_time'] < 4.0


def test_payload_study_cli_json(capsys):
    argv = ['payload-study', '--masses', '0,0.1', '--plant', 'reduced2', '--duration', '16', '--payload-time', '5',
            '--gamma', '0.5', '--json']
    assert design_cli.main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ('K', 'closed_loop_poles', 'overshoot_percent', 'settling_time', 'control_rms', 'bounds', 'runs'):
        assert key in d
    assert d['bounds']['pv_mrac']['on_target'] == 0.1 and d['bounds']['pv']['on_target'] == 0.0
    assert design_cli.main(['payload-study', '--masses', '-1']) == 2

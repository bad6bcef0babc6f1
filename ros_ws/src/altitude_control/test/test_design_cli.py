"""The altitude_design CLI: subcommands, --json contract, --plot, errors."""

import json
import math
from pathlib import Path

import pytest
import yaml

from altitude_control import design_cli
from altitude_control.node_defaults import DEFAULTS
from altitude_control.nodes.altitude_controller import SPEC

REQUIRED = (
    'K',
    'closed_loop_poles',
    'overshoot_percent',
    'peak_time',
    'rise_time',
    'settling_time',
    'steady_state_error',
    'control_rms',
)


def run_json(capsys, argv):
    assert design_cli.main(argv + ['--json']) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    data = json.loads(out[0])
    for key in REQUIRED:
        assert key in data, key
    return data


def test_pole_placement_json_reproduces_table_7_3_row_1(capsys):
    d = run_json(capsys, ['pole-placement', '--poles=-1.5+1.2j,-1.5-1.2j'])
    assert [round(k, 2) for k in d['K']] == [30.14, 24.51]
    assert sorted(map(tuple, d['closed_loop_poles'])) == [pytest.approx((-1.5, -1.2)), pytest.approx((-1.5, 1.2))]
    assert round(d['overshoot_percent'], 2) == 1.97 and round(d['settling_time'], 2) == 1.88
    assert round(d['control_rms'], 2) == 5.54 and d['steady_state_error'] == pytest.approx(-3.04e-4, rel=5e-3)


def test_lqr_q_diagonal_and_weight_forms_agree(capsys):
    a = run_json(capsys, ['lqr', '--q', '350,50', '--r', '1'])
    b = run_json(capsys, ['lqr', '--mu', '50', '--form', '3.97', '--nv', '7'])
    assert [round(k, 2) for k in a['K']] == [18.71, 18.86] == [round(k, 2) for k in b['K']]
    c = run_json(capsys, ['lqr', '--mu', '200', '--r', '0.1'])
    assert [round(k, 2) for k in c['K']] == [118.32, 62.71]  # Table 7.6, R = 0.1


def test_simulate_with_delay_and_saturation_and_plot(capsys, tmp_path):
    png = tmp_path / 'pv.png'
    d = run_json(
        capsys,
        [
            'simulate',
            '--controller',
            'pv',
            '--kp',
            '2',
            '--kv',
            '0.3',
            '--plant',
            'first_order',
            '--delay',
            '0.37',
            '--saturation',
            '1',
            '--plot',
            str(png),
        ],
    )
    assert d['K'] == [2.0, 0.3] and d['delay'] == 0.37 and d['saturation'] == 1.0
    assert d['settled'] and d['overshoot_percent'] == pytest.approx(0.52, abs=0.05)  # Table 7.13 column K_v = 0.3
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'
    m = run_json(capsys, ['simulate', '--controller', 'pv_mrac', '--plant', 'black_box', '--delay', '0.37'])
    assert m['settled'] and len(m['theta_final']) == 2
    mr = run_json(capsys, ['simulate', '--controller', 'mrac', '--plant', 'white_box', '--gamma', '1250'])
    assert not mr['settled'] and mr['saturation'] == 50.0
    pp = run_json(
        capsys,
        [
            'simulate',
            '--controller',
            'pv',
            '--poles=-1.5+1.2j,-1.5-1.2j',
            '--plant',
            'white_box',
            '--velocity',
            'measured',
            '--ts',
            '0.001',
            '--duration',
            '4.94',
        ],
    )
    assert pp['overshoot_percent'] == pytest.approx(1.97, abs=0.01)


def test_reproduce_prints_the_four_tables_side_by_side(capsys):
    assert design_cli.main(['reproduce']) == 0
    out = capsys.readouterr().out
    for title in ('Table 7.3', 'Table 7.4', 'Table 7.5', 'Table 7.6'):
        assert title in out
    assert out.count('paper') >= 4 * 5 * 5 and 'diff' in out and '2.795' in out
    d = run_json(capsys, ['reproduce'])
    assert set(d['tables']) == {'7.3', '7.4', '7.5', '7.6'}
    assert all(row['K_paper'] == [round(k, 2) for k in row['K']] for rows in d['tables'].values() for row in rows)
    assert math.isfinite(d['rise_time'])


def test_errors_are_reported_not_raised(capsys):
    assert design_cli.main(['pole-placement', '--poles=-1.5+1.2j']) == 2
    assert 'error' in capsys.readouterr().err
    assert design_cli.main(['simulate', '--controller', 'p', '--kd', '1']) == 2
    assert design_cli.main(['reproduce', '--tables', '9.9']) == 2
    with pytest.raises(SystemExit):
        design_cli.main(['pole-placement', '--poles=abc'])


def test_config_file_holds_the_node_defaults():
    path = Path(__file__).resolve().parent.parent / 'config' / 'altitude_controller.yaml'
    params = yaml.safe_load(path.read_text())['altitude_controller']['ros__parameters']
    assert set(params) == set(SPEC.names)
    for name, value in {**DEFAULTS, **SPEC.defaults()}.items():
        assert params[name] == value, name
        assert type(params[name]) is type(value), name  # ROS parameters are statically typed

"""altitude_analyze subcommands: one JSON object each, keys as specified."""

import json

import numpy as np
import pytest

from altitude_control.analyze_cli import main


def run_json(capsys, *argv):
    assert main(list(argv) + ['--json']) == 0
    return json.loads(capsys.readouterr().out)


def test_delay_lambert_json(capsys, tmp_path):
    out = run_json(
        capsys,
        'delay',
        'lambert',
        '--overshoot',
        '2.3',
        '--peak-time',
        '3.055',
        '--kp',
        '1.31',
        '--plot',
        str(tmp_path / 'l.png'),
    )
    for key in (
        'zeta',
        'omega_n',
        'dominant_roots',
        'delay',
        'exact',
        'residual',
        'joint_delay',
        'joint_gain',
        'branch',
        'partial_matches',
        'explanation',
    ):
        assert key in out
    assert out['exact'] is False
    assert out['dominant_roots'][0] == pytest.approx([-1.2348, 1.0283], abs=1e-4)
    assert (tmp_path / 'l.png').stat().st_size > 1000


def test_roots_json_and_plot(capsys, tmp_path):
    out = run_json(capsys, 'roots', '--kp', '2', '--kv', '0.3', '--td', '0.37', '--plot', str(tmp_path / 's.png'))
    roots = [complex(*r) for r in out['roots']]
    assert roots[0] == pytest.approx(-3.19505 + 5.58199j, abs=1e-4)
    assert all(a.real >= b.real - 1e-9 for a, b in zip(roots, roots[1:]))
    assert out['table_7_11_agrees'] is False and 'Table 7.11' in out['table_7_11_note']
    assert out['rightmost_origin'] == 'neutral chain, k = 0'
    assert (tmp_path / 's.png').exists()


def test_roots_matrix_form(capsys):
    out = run_json(
        capsys, 'roots', '--A0', '[[0,1],[0,-7.6687]]', '--A1', '[[0,0],[-9.4944,0]]', '--td', '0.37', '--count', '2'
    )
    assert complex(*out['roots'][0]) == pytest.approx(-1.2576 + 1.8814j, abs=2e-4)
    assert out['verification']['proved'] is True


def test_stability_radius_json(capsys):
    out = run_json(capsys, 'stability-radius', '--preset', 'second-order', '--perturb', 'AB')
    assert out['radius'] == pytest.approx(0.5494, abs=6e-5)
    assert out['critical_s'] == [0.0, 0.0]
    assert np.array(out['worst_perturbation']).shape == (2, 4)
    assert out['dissertation']['radius_agrees'] is True
    assert out['verification']['passed'] is True


def test_stability_radius_first_order_says_why(capsys):
    out = run_json(capsys, 'stability-radius', '--preset', 'first-order', '--perturb', 'B')
    assert out['radius'] == pytest.approx(1.31 * 0.9451)
    assert any('--perturb AB' in n for n in out['dissertation']['notes'])
    assert out['gain_margins']['delta_Kg_interval'][1] == pytest.approx(2.2957, abs=1e-4)


def test_sysid_bags(capsys, tmp_path):
    import control
    from quad_sim.altitude_plants import reduced_second_order
    from altitude_control.analysis.bags import write_altitude_bag

    rng = np.random.default_rng(0)
    bags = []
    for k in range(3):
        t = np.arange(0, 15, 0.065)
        u = np.clip(np.sin(0.8 * t + k), -1, 1)
        y = control.forced_response(control.sample_system(reduced_second_order(0.9451, 0.1304), 0.065), t, u).outputs
        altitude = 1.0 + y + rng.normal(0, 1e-3, len(t))
        bags.append(str(write_altitude_bag(tmp_path / f'f{k}', t, altitude=altitude, command=u)))
    out = run_json(capsys, 'sysid', *bags)
    assert len(out['flights']) == 3
    lo, hi = out['summary']['Kg']['interval']
    assert lo < 0.9451 < hi
    assert out['flights'][0]['arx']['fit_percent'] > 90


def test_sysid_of_a_normalized_cmd_vel_bag_scales_by_control_vz_max(capsys, tmp_path):
    """A bag of ardrone_autonomy-style commands (fractions of control_vz_max): K_g in m/s terms only
    with --command-units normalized; read as m/s the gain would come out K_g * 0.7."""
    import control
    from quad_sim.altitude_plants import reduced_second_order
    from altitude_control.analysis.bags import write_altitude_bag

    t = np.arange(0, 15, 0.065)
    v = np.clip(0.6 * np.sin(0.8 * t), -0.7, 0.7)  # the commanded vertical speed [m/s]
    y = control.forced_response(control.sample_system(reduced_second_order(0.9451, 0.1304), 0.065), t, v).outputs
    bag = str(write_altitude_bag(tmp_path / 'normalized', t, altitude=1.0 + y, command=v / 0.7))
    as_si = run_json(capsys, 'sysid', bag)['flights'][0]['reduced']['Kg']
    scaled = run_json(capsys, 'sysid', bag, '--command-units', 'normalized', '--control-vz-max', '0.7')
    assert abs(scaled['flights'][0]['reduced']['Kg'] - 0.9451) < 0.01
    assert abs(as_si - 0.9451 * 0.7) < 0.01


def test_bad_matrix_and_unstable_nominal(capsys):
    with pytest.raises(SystemExit):
        main(['roots', '--A0', 'not json', '--A1', '[[0]]'])
    assert main(['stability-radius', '--A', '[[1]]', '--B', '[[0]]', '--FB', '[[1]]', '--json']) == 2
    assert 'not stable' in json.loads(capsys.readouterr().out.strip().splitlines()[-1])['error']


def test_stability_radius_parameter_case_table_7_16(capsys):
    out = run_json(
        capsys,
        'stability-radius',
        '--preset',
        'second-order',
        '--perturb',
        'AB',
        '--delta-kg',
        '-0.2',
        '--delta-tau',
        '-0.01',
    )
    c = out['parameter_case']
    assert c['norm'] == pytest.approx(1.5272, abs=6e-4)
    assert c['guaranteed_stable'] is False and c['stable'] is True


def test_custom_matrices_equal_preset(capsys):
    out = run_json(
        capsys,
        'stability-radius',
        '--A',
        '[[0,1],[0,-7.668711656441719]]',
        '--B',
        '[[0,0],[-9.494486196319018,0]]',
        '--FA',
        '[[1,0],[0,1]]',
        '--FB',
        '[[1,0],[0,1]]',
        '--td',
        '0.37',
    )
    assert out['radius'] == pytest.approx(0.5494, abs=6e-5)


def test_report_subset_writes_markdown(capsys, tmp_path):
    md = tmp_path / 'v.md'
    out = run_json(
        capsys, 'report', '--out-dir', str(tmp_path / 'fig'), '--markdown', str(md), '--sections', 'uncertainty'
    )
    assert all(v['verdict'] in ('reproduced', 'discrepancy') for v in out['verdicts'])
    text = md.read_text()
    assert '| (3.117)-(3.118) |' in text and '±0.4932' in text
    assert main(['report', '--out-dir', str(tmp_path), '--sections', 'nope']) == 2


def test_delay_lambert_real_root_branch(capsys):
    out = run_json(capsys, 'delay', 'lambert', '--real-root', '-2.0', '--kp', '1.31')
    assert out['branch']['case'] == 'one real dominant root'
    T = out['delay']
    assert -2.0 * np.exp(-2.0 * T) == pytest.approx(-1.31)


@pytest.mark.slow
def test_report_markdown_is_deterministic_and_matches_the_tracked_file(tmp_path, capsys):
    """`altitude_analyze report --markdown` writes the tracked docs/analysis_verdicts.md byte for byte
    (regenerating it changes nothing: no signed zeros or float noise in the text), and a second run
    (without figures, to save time) gives the same text up to the list of figures."""
    from pathlib import Path
    from altitude_control.analysis import report

    tracked = Path(__file__).resolve().parents[4] / 'docs' / 'analysis_verdicts.md'
    md = tmp_path / 'verdicts.md'
    assert main(['report', '--out-dir', str(tmp_path / 'fig'), '--markdown', str(md)]) == 0
    capsys.readouterr()
    first = md.read_text(encoding='utf-8')
    assert '-0.0000' not in first
    assert first == tracked.read_text(encoding='utf-8'), (
        'docs/analysis_verdicts.md is stale: regenerate it with the report command'
    )
    second = report.markdown(report.run(None))
    assert second == first.split('\n## Figures\n')[0]


def _flight(seed=0, offset_from=None):
    """A simulated flight record of (3.116): (t, u, y); from ``offset_from`` s on, the altitude is
    held by a +0.3 m/s command (a payload's input disturbance, which (3.116) has no term for)."""
    import control
    from quad_sim.altitude_plants import reduced_second_order

    rng = np.random.default_rng(seed)
    t = np.arange(0, 20, 0.065)
    u = np.clip(np.sin(0.8 * t + seed), -1, 1)
    y = (
        1.0
        + control.forced_response(control.sample_system(reduced_second_order(0.9451, 0.1304), 0.065), t, u).outputs
        + rng.normal(0, 1e-3, len(t))
    )
    if offset_from is not None:
        late = t >= offset_from
        u[late], y[late] = 0.3, y[late][0]
    return t, u, y


def test_sysid_on_a_bag_of_two_drones_asks_for_the_namespace(capsys, tmp_path):
    from altitude_control.analysis.bags import write_altitude_bag

    t, u, y = _flight()
    bag = str(write_altitude_bag(tmp_path / 'two', t, altitude=y, command=u, namespace=['/pv', '/pv_mrac']))
    assert main(['sysid', bag]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'holds 2 drones (namespaces /pv, /pv_mrac)' in err[0] and '--namespace' in err[0]
    out = run_json(capsys, 'sysid', bag, '--namespace', 'pv_mrac')
    assert out['flights'][0]['topics'] == {'altitude': '/pv_mrac/sonar_height', 'command': '/pv_mrac/cmd_vel'}
    assert out['flights'][0]['reduced']['fit_percent'] > 90
    assert main(['sysid', bag, '--namespace', '/nope']) == 2
    assert 'under /pv, /pv_mrac' in capsys.readouterr().err


def test_sysid_text_never_prints_none_and_explains_a_poor_fit(capsys, tmp_path):
    from altitude_control.analysis import sysid
    from altitude_control.analysis.bags import write_altitude_bag

    t, u, y = _flight(offset_from=10.0)
    bag = str(write_altitude_bag(tmp_path / 'payload', t, altitude=y, command=u, namespace='/ardrone'))
    assert main(['sysid', bag]) == 0
    text = capsys.readouterr().out
    assert 'None' not in text and 'poor fit' in text
    assert 'the altitude holds with a command of +0.30 m/s' in text and 'input disturbance' in text
    # an ARX model with a discrete pole on the negative real axis has no ZOH equivalent: said so, with the poles
    arx = {
        'continuous_num': None,
        'continuous_den': None,
        'a': (0.5, -0.24),
        'fit_percent': 99.0,
        'simulation_fit_percent': 80.0,
        'fpe': 1e-5,
        'mse': 1e-5,
    }
    lines = sysid.describe_flight('b', arx, {'Kg': 0.9, 'tau': 0.13, 'fit_percent': 95.0}, 100, 0.065)
    assert len(lines) == 1 and 'None' not in lines[0]
    assert 'no continuous-time equivalent (discrete poles -0.800, +0.300' in lines[0]

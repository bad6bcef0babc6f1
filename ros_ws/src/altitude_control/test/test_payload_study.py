"""Payload study (§5.6.2 / §7.7.2), reduced form: the hold criterion, the vectorised limit search,
the hanging mass, and the pinned finding that quad_sim's AR.Drone model does not reproduce the
dissertation's 120–135 g bounds (command authority ≈ 335 g, not a delay instability)."""

import json
import math

import numpy as np
import pytest

from altitude_control import design_cli
from altitude_control.payload_study import (
    CASES,
    DISSERTATION_LIMITS,
    AnalyticLimits,
    CaseSetup,
    HoldCriterion,
    Judgement,
    Study,
    StudyConfig,
    StudyPlan,
    analytic_limits,
    find_limits,
    hanging_payload_run,
    headline,
    judge,
    run_study,
    thrust_for_limit,
)

CRITERION = HoldCriterion(window=6.0)
CONFIG = StudyConfig(setup=CaseSetup.reduced(), criterion=CRITERION)
KG, TAU, M, G = 0.9451, 0.1304, 0.453, 9.81


def test_dissertation_bounds_are_the_printed_ones():
    """The dissertation states its bounds in the text, not in a table: §7.7.2.1 (Case 1, attached: PV
    120 g, Fig. 7.42; PV-MRAC 130 g, Fig. 7.41), §7.7.2.3 (Case 3, instantaneous: PV 125 g, PV-MRAC
    135 g, Figs. 7.47, 7.48), all four again in Chapter 8."""
    assert DISSERTATION_LIMITS == {
        'pv': {'attached': 0.120, 'instantaneous': 0.125},
        'pv_mrac': {'attached': 0.130, 'instantaneous': 0.135},
    }


@pytest.mark.parametrize(
    'z, u, reason',
    [
        (lambda t: np.ones_like(t), 0.3, ''),
        (lambda t: np.full_like(t, 0.75), 0.3, 'offset'),
        (lambda t: 1 + 0.15 * np.sin(3 * t), 0.3, 'oscillation'),
        (lambda t: 1 + 0.002 * np.exp(0.4 * (t - 10)) * np.sin(3 * t), 0.3, 'growing'),
        (lambda t: np.where((t > 12) & (t < 13), 0.05, 1.0), 0.3, 'ground'),
        (lambda t: np.full_like(t, 0.9), 1.0, 'saturated'),
        (lambda t: np.full_like(t, 0.1), 1.0, 'no take-off'),
    ],
)
def test_hold_criterion_names_the_first_failed_check(z, u, reason):
    t = np.arange(0, 20, 0.065)
    j = judge(t, z(t), np.full_like(t, u), start_time=0.0, criterion=CRITERION, from_ground=reason == 'no take-off')
    assert isinstance(j, Judgement) and j.reason == reason
    assert j.held == (reason == '') and j.stable == (reason in ('', 'offset'))


def test_analytic_limits_of_the_model():
    a = analytic_limits(CONFIG, 'pv')
    assert isinstance(a, AnalyticLimits)
    per_command = M * KG / (TAU * G)
    assert a.command_authority == pytest.approx(per_command, rel=1e-3) == pytest.approx(0.3347, abs=1e-3)
    assert a.max_thrust_newton == pytest.approx(10.81, abs=0.01)
    assert a.thrust == pytest.approx(10.812 / G - M, rel=1e-6)  # ≈ 649 g
    assert a.pv_offset_per_100g == pytest.approx(0.1494, abs=1e-3)  # u / K_p, K_p = 2
    assert a.pv_band == pytest.approx(0.2 * 2.0 * per_command, rel=1e-6)  # ≈ 134 g
    assert a.grams()['thrust'] == pytest.approx(1000 * a.thrust)


@pytest.fixture(scope='module')
def limits():
    return {case: find_limits(('pv', 'pv_mrac'), case, CONFIG, resolution=0.01) for case in CASES}


def test_search_brackets_real_limits_not_the_largest_mass_tried(limits):
    a = analytic_limits(CONFIG, 'pv')
    for case in CASES:
        for kind, lim in limits[case].items():
            assert not lim.censored, (case, kind)
            lo, hi = lim.stable_bracket
            assert hi - lo <= 0.01 and hi < 0.4  # the coarse grid went to 400 g
            # stability is lost at the ±1 m/s command authority (335 g), with the command pinned
            assert a.command_authority - 0.02 <= lim.stable <= a.command_authority, (case, kind, lim)
            assert lim.stable_reason in ('saturated', 'ground')
            assert lim.held_reason == 'offset'
        pv, mrac = limits[case]['pv'], limits[case]['pv_mrac']
        # PV leaves the ±0.2 m band where its steady offset u/K_p reaches it
        assert a.pv_band - 0.01 <= pv.held <= a.pv_band, case
        assert mrac.held >= pv.held  # the adaptation removes part of the offset


def test_model_does_not_reproduce_the_dissertation_bounds(limits):
    """Pinned: the model stays stable to ≈ 2.4–2.7× the drone's bounds (the physical reason: thrust/command
    authority, not the delayed loop) — see payload_study's docstring and verdict_note."""
    for case in CASES:
        for kind, lim in limits[case].items():
            assert lim.stable > 2.3 * DISSERTATION_LIMITS[kind][case]


def test_a_drone_with_the_thrust_margin_the_bounds_imply_loses_it_near_135_g():
    w, thrust = thrust_for_limit(0.135, CONFIG)
    assert w == pytest.approx(182.9, abs=0.5) and thrust / (M * G) == pytest.approx(1.30, abs=0.01)
    weak = StudyConfig(setup=CaseSetup.reduced(), criterion=CRITERION, rotor_speed_max=w)
    lim = find_limits(('pv',), 'instantaneous', weak, coarse=(0.0, 0.1, 0.2), resolution=0.01)['pv']
    assert 0.1 <= lim.stable <= 0.135 and lim.stable_reason in ('ground', 'saturated')


def test_hanging_100_g_mass_is_held_by_both():
    runs = {k: hanging_payload_run(k, CONFIG, duration=12.0) for k in ('pv', 'pv_mrac')}
    for r in runs.values():
        assert r.held and r.peak_to_peak < 0.02, r
        assert 5.0 < r.max_swing_deg < 10.0
        # the swing modulates the rope tension at twice the pendulum frequency: sub-millimetre altitude ripple
        assert r.oscillation_amplitude < 1e-3
    assert abs(runs['pv'].drift) < 1e-4 and runs['pv_mrac'].drift > 0  # PV-MRAC is still adapting the offset away
    # the rope's tension is the 100 g on average: PV keeps its 0.149 m offset
    assert runs['pv'].mean_error == pytest.approx(-0.1494, abs=0.01)
    assert runs['pv_mrac'].mean_error > runs['pv'].mean_error


def test_progress_bars_only_on_a_terminal(monkeypatch, capsys):
    from altitude_control import payload_study

    config = StudyConfig(setup=CaseSetup.reduced(), criterion=CRITERION, progress=True)
    monkeypatch.setattr(payload_study, '_stderr_is_terminal', lambda: True)
    payload_study.simulate_case([('pv', 0.0)], 'attached', config, label='tty')
    assert '\r' in capsys.readouterr().err  # tqdm redraws its bar on a terminal
    monkeypatch.setattr(payload_study, '_stderr_is_terminal', lambda: False)
    payload_study.simulate_case([('pv', 0.0)], 'attached', config, label='log')
    assert capsys.readouterr().err == 'payload study: attached log: 1 runs\n'


def test_payload_study_cli(tmp_path, capsys):
    plot = tmp_path / 'payload.png'
    argv = ['payload-study', '--masses', '0,0.2,0.4', '--resolution', '50', '--json', '--plot', str(plot)]
    assert design_cli.main(argv) == 0
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    # progress on stderr: not a terminal here, so one line per batch and no tqdm carriage returns
    assert 'payload study: attached pv,pv_mrac round 0: 6 runs' in captured.err and '\r' not in captured.err
    for key in (
        'K',
        'closed_loop_poles',
        'overshoot_percent',
        'settling_time',
        'criterion',
        'limits',
        'hanging',
        'note',
        'analytic_g',
        'runtime_s',
    ):
        assert key in d
    assert d['mode'] == 'reduced' and d['reproduced'] is False and 'NOT REPRODUCED' in d['note']
    lim = d['limits']['instantaneous']['pv']
    assert lim['dissertation_g'] == 125.0 and lim['held_bracket_g'][1] - lim['held_bracket_g'][0] <= 50
    assert d['hanging']['pv']['held'] and plot.stat().st_size > 10_000
    assert d['criterion']['band'] == 0.2 and '± 0.2 m' in d['criterion']['text']

    assert (
        design_cli.main(
            ['payload-study', '--masses', '0,0.2,0.4', '--resolution', '100', '--no-hanging', '--no-progress']
        )
        == 0
    )
    out = capsys.readouterr()
    assert 'criterion: held =' in out.out and 'dissertation [g]' in out.out and out.err == ''
    assert design_cli.main(['payload-study', '--masses', '-1']) == 2
    assert math.isfinite(d['runtime_s'])


def test_headline_compares_held_with_held_first_then_stable_with_its_assumption():
    plan = StudyPlan(coarse=(0.0, 0.1, 0.2, 0.3, 0.4), resolution=0.01, refine_points=4)
    study = run_study(('pv',), CONFIG, plan, hanging=False)
    assert isinstance(study, Study) and study.display['instantaneous'].index('pv', 0.0) >= 0
    first, second, third = headline(study)
    # 1: the study's ±0.2 m "held" limit for PV (≈ 133 g, the band over the offset per gram) beside the
    # dissertation's 120 g / 125 g
    assert first.startswith('held (mean altitude within 1 ± 0.2 m')
    held_pv = [round(1000 * study.limits[c]['pv'].held) for c in CASES]
    assert all(125 <= g <= 135 for g in held_pv), held_pv
    assert f'pv attached {held_pv[0]} g (dissertation 120 g)' in first
    assert f'pv instantaneous {held_pv[1]} g (dissertation 125 g)' in first
    # 2: the ≈ 330 g stable limit and the assumption it rests on
    assert 'stable' in second and 'sized for the unloaded drone, without integral action' in second
    assert 'carries at most 335 g' in second
    # 3: the other assumption, computed from the rotor limit: 4 a ω_max² / g − m ≈ 649 g
    assert 'with integral action' in third and '649 g' in third and '10.81 N' in third

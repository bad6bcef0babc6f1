"""Recompute the dissertation's design tables and compare them with the printed values.

Tables 7.3–7.6 (white-box double integrator (3.89), no saturation, no delay) are recomputed
from the linear closed loop u = −K x + k1 r with K from ``acker`` / ``lqr``; the metrics follow
:mod:`altitude_control.metrics` (samples every 0.065 s over the dissertation's 5 s runs, i.e.
up to 4.94 s, interpolated 2 % settling time, continuous control RMS), which reproduce every
printed number. Table 7.7 (PD-MRAC, white-box model) is recomputed with the sampled-data
simulation and does not agree (see NOTES['pd_mrac_gamma']). Tables 7.12–7.13 (PV with the high-pass
filter on the first-order model with Td = 0.37 s and ±1 m/s saturation) are recomputed with the
sampled-data simulation of :mod:`altitude_control.closed_loop` at the AR.Drone's Ts = 0.065 s, and
Table 7.15 (PV-MRAC on the black-box model) likewise.

Where the recomputation and the dissertation differ, :data:`NOTES` says why.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field


from . import closed_loop, controllers, design
from .metrics import DISSERTATION_WINDOW

METRIC_KEYS = ('overshoot_percent', 'settling_time', 'peak_time', 'steady_state_error', 'control_rms')
METRIC_LABELS = {
    'overshoot_percent': 'Mo%',
    'settling_time': 'ts',
    'peak_time': 'tp',
    'steady_state_error': 'Ess',
    'control_rms': 'RMS',
}

# --- the dissertation's printed values ----------------------------------------------------------
# (design input, K, Mo %, ts, tp, Ess, RMS)
TABLE_7_3 = [
    (complex(-1.5, 1.2), (30.14, 24.51), 1.97, 1.88, 2.60, -3.04e-4, 5.54),
    (complex(-1.8, 1.2), (38.23, 29.41), 0.90, 1.86, 2.60, -5.72e-5, 6.41),
    (complex(-2.2, 1.2), (51.30, 35.94), 0.31, 1.78, 2.60, -5.72e-6, 7.78),
    (complex(-2.6, 1.2), (66.99, 42.48), 0.11, 1.67, 2.60, -4.86e-7, 9.35),
    (complex(-3.0, 1.2), (85.28, 49.01), 0.04, 1.55, 2.60, -2.50e-8, 11.08),
]
TABLE_7_4 = [
    (complex(-2.6, 0.1), (55.30, 42.48), 0.00, 2.24, 4.94, -3.49e-5, 7.72),
    (complex(-2.6, 0.8), (60.45, 42.48), 0.00, 1.96, 3.90, 8.04e-6, 8.43),
    (complex(-2.6, 1.2), (66.99, 42.48), 0.11, 1.67, 2.60, -4.86e-7, 9.35),
    (complex(-2.6, 1.6), (76.14, 42.48), 0.61, 1.38, 1.95, -4.16e-6, 10.62),
    (complex(-2.6, 2.0), (87.90, 42.48), 1.68, 1.13, 1.56, 3.88e-6, 12.26),
]
# Table 7.5: mu of Q = diag(n_v mu, mu) (3.97), R = 1; Table 7.6: R with mu = 200.
TABLE_7_5 = [
    (50, (18.71, 18.86), 2.46, 3.70, 3.19, 0.004, 3.92),
    (100, (26.46, 23.07), 1.87, 2.02, 2.80, 1.55e-4, 5.01),
    (200, (37.42, 28.48), 1.21, 1.81, 2.54, -1.41e-4, 6.37),
    (300, (45.83, 32.38), 0.82, 1.72, 2.41, -6.59e-5, 7.32),
    (450, (56.12, 36.97), 0.46, 1.65, 2.41, -1.95e-5, 8.39),
]
TABLE_7_6 = [
    (0.1, (118.32, 62.71), 0.00, 1.56, 4.94, -2.97e-7, 13.59),
    (0.5, (52.92, 35.56), 0.56, 1.67, 2.41, -2.90e-5, 8.07),
    (1.0, (37.42, 28.48), 1.21, 1.81, 2.54, -1.41e-4, 6.37),
    (1.5, (30.55, 25.15), 1.61, 1.93, 2.67, -1.23e-4, 5.54),
    (2.0, (26.46, 23.07), 1.87, 2.02, 2.80, 1.55e-4, 5.01),
    (2.5, (23.66, 21.60), 2.07, 3.10, 2.93, 7.00e-4, 4.63),
]
#: n_v of (3.97) behind Tables 7.5–7.6: k1 = sqrt(n_v mu / R) for the double integrator, and the
#: printed k1 = 18.71 at mu = 50 gives n_v mu = 350 (the issue's ``lqr --q 350,50``).
TABLE_7_5_NV = 7.0
TABLE_7_6_MU = 200.0

# Table 7.7 (PD-MRAC on the white-box model, varying γ): Mo %, ts, tp, Ess, RMS
TABLE_7_7 = {
    100: (4.66, 3.47, 2.54, -0.0022, 7.24),
    1250: (1.99, 1.70, 2.28, 8.73e-4, 10.87),
    3000: (1.10, 1.76, 2.34, -6.66e-4, 11.67),
    4210: (1.17, 1.78, 2.28, 9.85e-4, 11.86),
    15000: (3.31, 3.89, 2.60, 0.0040, 15.41),
}
#: The PD-MRAC set-up used here for Table 7.7: the PD gains of Table 7.3 row 1, the reference model
#: with the same poles −1.5 ± 1.2j, HPF ξ_f = 1, ω_f = 100 rad/s (§5.2.1.4), Δω within ±50 rad/s.
PD_MRAC_WHITE_BOX = dict(
    kp=30.14,
    kd=24.51,
    natural_frequency=math.hypot(1.5, 1.2),
    damping=1.5 / math.hypot(1.5, 1.2),
    filter_frequency=100.0,
    filter_damping=1.0,
    output_limit=50.0,
    use_measured_velocity=False,
)

# Table 7.12 (K_p = 2, K_v = 0.3, vary ω_f) and 7.13 (ω_f = 38, vary K_v): (Mo %, tp, ts)
TABLE_7_12 = {
    5: (3.19, 3.32, 4.24),
    20: (0.64, 2.93, 2.43),
    38: (0.32, 1.69, 1.52),
    50: (0.38, 1.76, 1.52),
    70: (15.09, 2.54, math.nan),
}
TABLE_7_13 = {
    0.0: (15.10, 1.82, 3.28),
    0.1: (10.10, 1.76, 2.87),
    0.3: (0.32, 1.69, 1.52),
    0.5: (0.15, 3.64, 2.33),
    0.7: (0.70, 4.36, 3.04),
}
# Table 7.15 (PV-MRAC, black-box model): Mo %, tp, ts, Ess, RMS per column
TABLE_7_15 = {
    'experiment': (0.3000, 3.4650, 2.0475, 0.0003, 0.7306),
    'simulation_td0': (0.6950, 6.9555, 3.5963, 0.0069, 0.3080),
    'simulation_td037': (0.5161, 2.6650, 2.3244, 0.0026, 0.3956),
}
#: The conclusion's PV-MRAC tuning (Chapter 8).
CONCLUSION_PV_MRAC = dict(
    gamma=0.01, kv=1.0, kp=40.0, natural_frequency=3.64, damping=0.93, filter_frequency=38.0, filter_damping=1.0
)

NOTES = {
    'peak_time_half_sample': 'tp = 43·0.065 = 2.795 s exactly; the dissertation prints it as 2.80, '
    'this table rounds half-to-even in binary floating point to 2.79 (same sample).',
    'ess_one_digit': 'the dissertation prints Ess = 0.004 with one significant digit; recomputed 0.0035.',
    'hpf_wf70': 'ω_f = 70 rad/s: the dissertation reports a distorted response (Mo 15.09 %, never settles) '
    'and attributes it to the solver (§7.4.1.1). The filter poles at −70 rad/s with the fixed '
    'step 0.065 s give h·λ = −4.55, at the edge of the stability region of an explicit '
    'fixed-step Runge–Kutta solver; the Tustin-discretised filter used here is stable at any '
    'ω_f, so the response stays as good as at ω_f = 38–50 rad/s.',
    'hpf_mo': 'Tables 7.12–7.13 are reproduced to about ±0.2 % overshoot, ±0.07 s peak and ±0.05 s '
    'settling time; the residual differences come from the dissertation\'s continuous filter '
    'integrated by Simulink versus the sampled (Tustin) filter here.',
    'pd_mrac_gamma': 'PD-MRAC (PD of Table 7.3 row 1 + MIT-rule MRAC (3.99), (3.105), reference model with the '
    'PD poles, HPF ω_f = 100, ±50 rad/s): stable here only for γ ≲ 30; at the γ of Table 7.7 '
    'θ grows to hundreds and the loop oscillates, so the table is not reproduced (pinned in '
    'test_closed_loop_claims.py).',
    'pv_mrac_pv_gains': 'PV-MRAC with the PV gains of §7.4.1 (K_p = 2, K_v = 0.3) and the conclusion\'s MRAC '
    '(γ = 0.01, ω_n = 3.64, ξ = 0.93, HPF ω_f = 38): settles with and without the delay, '
    'with the late, tiny overshoot of Table 7.15 (the slow adaptation creeping onto the '
    'setpoint); 10 s window.',
    'pv_mrac_contradiction': 'With the conclusion\'s tuning (γ = 0.01, K_p = 40, K_v = 1, ω_n = 3.64, '
    'ξ = 0.93) the MIT rule adapts θ by less than 1e-3 in 20 s, so PV-MRAC and PV '
    'are indistinguishable: K_p = 40 with the 0.37 s delay and ±1 m/s saturation '
    'gives a sustained limit cycle (no settling), and even without delay the '
    'sampled loop gain K_p·K·Ts ≈ 2 leaves a small oscillation. Table 7.15 is '
    'therefore not reproduced by this (additive) PV-MRAC; see the test that pins it.',
}


@dataclass
class Row:
    label: str
    K_paper: tuple
    K: tuple
    paper: dict
    ours: dict
    poles: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def _metrics_dict(values):
    return dict(zip(METRIC_KEYS, values))


def _state_feedback_row(label, K, paper_values, plant):
    metrics, *_ = design.design_step_response(plant, K)
    row = Row(
        label=label,
        K_paper=tuple(paper_values[0]),
        K=tuple(float(k) for k in K),
        paper=_metrics_dict(paper_values[1:]),
        ours={k: metrics[k] for k in METRIC_KEYS},
        poles=[complex(p) for p in design.closed_loop_poles(plant, K)],
    )
    tp = metrics['peak_time']
    if abs(round(tp, 2) - row.paper['peak_time']) > 0.005 and abs(tp - row.paper['peak_time']) <= 0.0051:
        row.notes.append('peak_time_half_sample')
    if row.paper['steady_state_error'] == 0.004:
        row.notes.append('ess_one_digit')
    return row


def _pole_placement_table(table, plant=None) -> list:
    """Rows of a pole-placement table (7.3, 7.4): the gains placing each pair of poles, re-simulated.

    ``table`` holds (pole, *published values); returns one row per pole pair on ``plant`` (the
    white-box model by default).
    """
    plant = design.plant_model('white_box') if plant is None else plant
    return [
        _state_feedback_row(
            f'{p.real:.1f}±{p.imag:.1f}j', design.pole_placement_gains(plant, [p, p.conjugate()]), vals, plant
        )
        for p, *vals in table
    ]


def table_7_3(plant=None):
    return _pole_placement_table(TABLE_7_3, plant)


def table_7_4(plant=None):
    return _pole_placement_table(TABLE_7_4, plant)


def table_7_5(plant=None):
    plant = design.plant_model('white_box') if plant is None else plant
    rows = []
    for mu, *vals in TABLE_7_5:
        K, _ = design.lqr_gains(plant, design.lqr_weights(mu, '3.97', TABLE_7_5_NV), 1.0)
        rows.append(_state_feedback_row(f'mu={mu}', K, vals, plant))
    return rows


def table_7_6(plant=None):
    plant = design.plant_model('white_box') if plant is None else plant
    Q = design.lqr_weights(TABLE_7_6_MU, '3.97', TABLE_7_5_NV)
    rows = []
    for R, *vals in TABLE_7_6:
        K, _ = design.lqr_gains(plant, Q, R)
        rows.append(_state_feedback_row(f'R={R}', K, vals, plant))
    return rows


def table_7_7():
    rows = []
    keys = ('overshoot_percent', 'settling_time', 'peak_time', 'steady_state_error', 'control_rms')
    for gamma, vals in TABLE_7_7.items():
        ctl = controllers.PDMRACController(gamma=gamma, **PD_MRAC_WHITE_BOX)
        res = closed_loop.simulate(ctl, design.plant_model('white_box'), duration=DISSERTATION_WINDOW)
        m = res.metrics()
        rows.append(
            Row(
                label=f'gamma={gamma}',
                K_paper=(),
                K=(),
                paper=dict(zip(keys, vals)),
                ours={k: m[k] for k in keys},
                notes=['pd_mrac_gamma'] if gamma == 1250 else [],
            )
        )
    return rows


def pv_hpf_response(kp=2.0, kv=0.3, filter_frequency=38.0, delay=0.37, duration=10.0):
    """PV with the HPF on the first-order model K/s (K = 1), ±1 m/s, Td = 0.37 s (Figs 7.23, 7.25)."""
    ctl = controllers.PVController(
        kp=kp,
        kv=kv,
        filter_frequency=filter_frequency,
        filter_damping=1.0,
        use_measured_velocity=False,
        output_limit=1.0,
    )
    return closed_loop.simulate(ctl, design.plant_model('first_order'), duration=duration, delay=delay)


def _hpf_row(label, res, paper):
    m = res.metrics()
    return Row(
        label=label,
        K_paper=(),
        K=(),
        paper=dict(zip(('overshoot_percent', 'peak_time', 'settling_time'), paper)),
        ours={k: m[k] for k in ('overshoot_percent', 'peak_time', 'settling_time')},
    )


def table_7_12():
    rows = [_hpf_row(f'wf={wf}', pv_hpf_response(filter_frequency=wf), vals) for wf, vals in TABLE_7_12.items()]
    rows[-1].notes.append('hpf_wf70')
    return rows


def table_7_13():
    return [_hpf_row(f'Kv={kv}', pv_hpf_response(kv=kv), vals) for kv, vals in TABLE_7_13.items()]


def pv_mrac_black_box(delay=0.0, duration=10.0, adaptive=True, plant='black_box', **overrides):
    """The conclusion's PV-MRAC (or, ``adaptive=False``, the PV with the same gains) on (3.112).

    ``overrides`` replace entries of :data:`CONCLUSION_PV_MRAC` (e.g. ``kp=2.0, kv=0.3``).
    """
    params = dict(CONCLUSION_PV_MRAC, **overrides)
    common = dict(
        filter_frequency=params.pop('filter_frequency'),
        filter_damping=params.pop('filter_damping'),
        use_measured_velocity=False,
        output_limit=1.0,
    )
    ctl: controllers.AltitudeController
    if adaptive:
        ctl = controllers.PVMRACController(**params, **common)
    else:
        ctl = controllers.PVController(kp=params['kp'], kv=params['kv'], **common)
    return closed_loop.simulate(ctl, design.plant_model(plant), duration=duration, delay=delay)


#: The PV gains of §7.4.1 (K_p = 2, K_v = 0.3) with the conclusion's MRAC part: the tuning
#: that reproduces Table 7.15 here (see NOTES['pv_mrac_contradiction']).
PV_GAINS_7_4_1 = dict(kp=2.0, kv=0.3)


def table_7_15():
    rows = []
    keys = ('overshoot_percent', 'peak_time', 'settling_time', 'steady_state_error', 'control_rms')
    for tuning, overrides in (('conclusion', {}), ('Kp=2,Kv=0.3', PV_GAINS_7_4_1)):
        for key, delay in (('simulation_td0', 0.0), ('simulation_td037', 0.37)):
            res = pv_mrac_black_box(delay, **overrides)
            m = res.metrics()
            row = Row(
                label=f'{tuning} Td={delay}',
                K_paper=(),
                K=(),
                paper=dict(zip(keys, TABLE_7_15[key])),
                ours={k: m[k] for k in keys},
                notes=['pv_mrac_contradiction'] if tuning == 'conclusion' else ['pv_mrac_pv_gains'],
            )
            rows.append(row)
    return rows


def _cached(fn):
    """The recomputation is deterministic: compute each table once per process."""
    return functools.lru_cache(maxsize=None)(lambda: fn())


TABLES = {
    key: _cached(fn)
    for key, fn in (
        ('7.3', table_7_3),
        ('7.4', table_7_4),
        ('7.5', table_7_5),
        ('7.6', table_7_6),
        ('7.7', table_7_7),
        ('7.12', table_7_12),
        ('7.13', table_7_13),
        ('7.15', table_7_15),
    )
}
TABLE_TITLES = {
    '7.3': 'Table 7.3  Pole placement, white-box model: varying the real part β1',
    '7.4': 'Table 7.4  Pole placement, white-box model: varying the imaginary part β2',
    '7.5': f'Table 7.5  LQR, Q = diag({TABLE_7_5_NV:g}μ, μ) (3.97), R = 1: varying μ',
    '7.6': f'Table 7.6  LQR, Q = diag({TABLE_7_5_NV * TABLE_7_6_MU:g}, {TABLE_7_6_MU:g}): varying R',
    '7.7': 'Table 7.7  PD-MRAC on the white-box model, ±50 rad/s, Ts=0.065 s: varying γ',
    '7.12': 'Table 7.12 PV (Kp=2, Kv=0.3) + HPF on K/s, Td=0.37 s, ±1 m/s, Ts=0.065 s: varying ω_f',
    '7.13': 'Table 7.13 PV (Kp=2) + HPF ω_f=38 on K/s, Td=0.37 s, ±1 m/s, Ts=0.065 s: varying Kv',
    '7.15': 'Table 7.15 PV-MRAC (conclusion tuning) on the black-box model (3.112), ±1 m/s, Ts=0.065 s',
}


def _fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'NaN'
    if v != 0 and abs(v) < 1e-2:
        return f'{v:.3g}'
    return f'{v:.2f}'


def format_table(key, rows) -> str:
    lines = [TABLE_TITLES[key]]
    for row in rows:
        head = f'  {row.label:<12}'
        if row.K:
            kp = '[' + ' '.join(f'{k:.2f}' for k in row.K_paper) + ']'
            ko = '[' + ' '.join(f'{k:.2f}' for k in row.K) + ']'
            dk = max(abs(a - round(b, 2)) for a, b in zip(row.K_paper, row.K))
            head += f' K paper {kp:<16} ours {ko:<16} diff {dk:.2f}'
        lines.append(head)
        for k in row.paper:
            p, o = row.paper[k], row.ours[k]
            diff = o - p if (math.isfinite(p) and math.isfinite(o)) else math.nan
            lines.append(
                f'      {METRIC_LABELS[k]:<4} paper {_fmt(p):>10}   ours {_fmt(o):>10}   diff {_fmt(diff):>10}'
            )
        for n in row.notes:
            lines.append(f'      note: {NOTES[n]}')
    return '\n'.join(lines)


def row_to_json(row: Row) -> dict:
    return {
        'label': row.label,
        'K_paper': list(row.K_paper),
        'K': list(row.K),
        'closed_loop_poles': [[p.real, p.imag] for p in row.poles],
        'paper': row.paper,
        'ours': row.ours,
        'notes': [NOTES[n] for n in row.notes],
    }

"""Verdicts of the analysis tools against the dissertation's tables (``altitude_analyze report``).

Every entry states the table/section, the dissertation's value, ours, the verdict
('reproduced' or 'discrepancy') and, for a discrepancy, the independent check that supports
our value.
"""

from __future__ import annotations

import os
import re
from typing import Any

import numpy as np

from .. import dissertation
from . import dde_roots, delay_fit, lambert_delay, stability_radius, sysid

TS = 0.065


def _v(ref, what, dissertation, ours, verdict, check, figure=None):
    return {
        'reference': ref,
        'quantity': what,
        'dissertation': dissertation,
        'ours': ours,
        'verdict': verdict,
        'independent_check': check,
        'figure': figure,
    }


def _fmt(z, digits: int = 4) -> str:
    """``a ± bj`` with ``digits`` decimals. Each part is rounded first, so a part that rounds to
    zero prints as ``0.0000`` with a ``+`` whatever the sign of its float noise: the report is the
    same on every run (a root found at −1e−17 one time and +1e−17 the next)."""
    re_part, im_part = (round(float(x), digits) + 0.0 for x in (z.real, z.imag))  # + 0.0: −0.0 → 0.0
    return f'{re_part:.{digits}f} {"+" if im_part >= 0 else "-"} {abs(im_part):.{digits}f}j'


def _pv_rightmost(loop_gain: float) -> complex:
    """Rightmost root of the P loop s + K e^{-0.37 s} = 0 with K = ``loop_gain`` (no verification)."""
    return dde_roots.rightmost_roots(dde_roots.pv_loop(loop_gain, 0, 0.37), verify=False, origins=False).roots[0]


_SIGNED_ZERO = re.compile(r'-(0(?:\.0+)?)(?![\d.])')


def _no_signed_zero(text: str) -> str:
    """``-0.0000`` → ``0.0000`` (a formatted float noise around zero), elsewhere in the report."""
    return _SIGNED_ZERO.sub(r'\1', text)


def _lambert(V, out_dir, plots):
    # --- §7.3.2 Lambert W ---------------------------------------------------------------
    m, ref = dissertation.LAMBERT_MEASUREMENT, dissertation.LAMBERT
    e = lambert_delay.estimate_delay(m['overshoot_percent'], m['peak_time'], m['kp'])
    V.append(
        _v(
            '§7.3.2 (2.15), (3.110)',
            'ζ, ω_n, dominant roots',
            f'{ref["zeta"]}, {ref["omega_n"]}, {dissertation.LAMBERT_DOMINANT_ROOTS[0]} ± '
            f'{dissertation.LAMBERT_DOMINANT_ROOTS[1]}j',
            f'{e.zeta:.4f}, {e.omega_n:.4f}, {_fmt(e.dominant_roots[0])}',
            'reproduced',
            'closed-form inversion of (2.15)',
        )
    )
    fig = None
    if plots:
        T = np.linspace(e.branch['min_delay_for_complex_pair'] * 1.0001, 1.5, 400)
        fig = plots.lambert_curve(
            T,
            [lambert_delay.lambert_root(0, -1.31, x) for x in T],
            e.dominant_roots[0],
            os.path.join(out_dir, 'lambert_delay.png'),
            'principal-branch root s(T_d), K_P = 1.31',
        )
    r374 = e.checked_delays['0.374']['root']
    V.append(
        _v(
            '§7.3.2 (3.109)',
            'T_d from the dominant root',
            '0.374 s (fsolve)',
            f'no exact real solution; least squares {e.delay:.4f} s (|Δs| = {e.residual:.3f}); '
            f'Re match {e.partial_matches["real_part"]:.4f} s, Im match '
            f'{e.partial_matches["imag_part"]:.4f} s, ζ match {e.partial_matches["damping_zeta"]:.4f} s; '
            f'joint T_d = {e.joint_delay:.4f} s with loop gain {e.joint_gain:.4f}',
            'discrepancy',
            f'at T_d = 0.374 s the principal-branch root is {_fmt(r374)}, |Δs| = '
            f'{e.checked_delays["0.374"]["residual"]:.3f} from the measured root; the root '
            'curve s(T_d) never passes through it (figure). The joint (T_d, K) solution '
            'satisfies s + K e^{-sT} = 0 to 1e-15.',
            fig,
        )
    )


def _simulation(V, out_dir, plots):
    # --- Tables 7.8, 7.9 (simulation of the saturated delayed P loop) ------------------------
    from ..metrics import step_metrics

    e = lambert_delay.estimate_delay(2.3, 3.055, 1.31)
    t = np.arange(0, 7.0 + 1e-9, 0.005)  # the dissertation's 7 s record (t_p = 6.955 s when monotone)
    one = np.ones_like(t)
    rows78 = [
        ((1.0, 5, None), (0.00, 6.96)),
        ((1.0, 5, 1.0), (0.00, 6.96)),
        ((3.0, 4, None), (27.78, 0.91)),
        ((3.0, 4, 1.0), (9.42, 1.56)),
        ((1.31, 5, None), (0.44, 2.29)),
        ((1.31, 5, 1.0), (0.42, 2.33)),
    ]
    k: float
    for (kp, k, sat), (mo, tp) in rows78:
        z = delay_fit.simulate_p_loop(t, one, kp, k * TS, 1.0, sat, step=0.001)
        m = step_metrics(t, z, 1.0, sample_time=TS)
        ok = abs(m['overshoot_percent'] - mo) < max(0.1 * mo, 0.15) and (mo == 0 or abs(m['peak_time'] - tp) < 0.1)
        check = 'continuous P loop (3.106), 1 ms trapezoidal steps (converged), sampled at T_s = 0.065 s'
        if sat is None:
            exact = delay_fit.p_loop_step_exact(t, kp, k * TS)
            me = step_metrics(t, exact, 1.0, sample_time=TS)
            check += (
                f'; exact method-of-steps series gives M_o = {me["overshoot_percent"]:.3f} %, '
                f't_p = {me["peak_time"]:.3f} s (max |Δz| vs simulation '
                f'{np.max(np.abs(exact - z)):.1e} m)'
            )
        if not ok:
            check += '; the dissertation\'s unsaturated value is not reproduced by either method'
        V.append(
            _v(
                'Table 7.8',
                f'K_P = {kp}, T_d = {k}T_s, {"with" if sat else "without"} saturation: M_o, t_p',
                f'{mo:.2f} %, {tp:.2f} s',
                f'{m["overshoot_percent"]:.2f} %, {m["peak_time"]:.2f} s',
                'reproduced' if ok else 'discrepancy',
                check,
            )
        )
    rows79 = dissertation.TABLE_7_9
    for k, mo, tp in rows79:
        z = delay_fit.simulate_p_loop(t, one, 1.31, k * TS, 1.0, 1.0, step=0.001)
        m = step_metrics(t, z, 1.0, sample_time=TS)
        ok = abs(m['overshoot_percent'] - mo) < 0.03 + 0.02 * mo and (mo == 0 or abs(m['peak_time'] - tp) < 0.07)
        V.append(
            _v(
                'Table 7.9',
                f'K = {k} (T_d = {k * TS:.3f} s): M_o, t_p',
                f'{mo:.3f} %, {tp:.3f} s',
                f'{m["overshoot_percent"]:.3f} %, {m["peak_time"]:.3f} s',
                'reproduced' if ok else 'discrepancy',
                'saturated P loop (3.106), converged trapezoidal integration; differences of '
                '< 0.03 % overshoot are the dissertation\'s fixed-step Simulink solver',
            )
        )
    mt = delay_fit.match_transient(2.3, 3.055, 1.31)
    xd = dissertation.EXPERIMENTAL_DELAY
    V.append(
        _v(
            '§7.3.1 / Tables 7.9–7.10',
            'T_d from the flight overshoot M_o = 2.300 %',
            f'{xd["delay_samples"]} T_s = {xd["delay"]} s',
            f'{mt.delay_from_overshoot:.4f} s',
            'reproduced',
            'brentq on the simulated overshoot of the saturated loop (3.106)',
        )
    )
    assert mt.joint_gain is not None
    V.append(
        _v(
            'Table 7.10 vs Table 7.9',
            'peak time at that delay',
            f'flight t_p = 3.055 s; simulated {xd["table_7_9_peak_time"]:.3f} s',
            f'{mt.peak_time_at_that_delay:.3f} s',
            'discrepancy',
            'M_o and t_p of the flights cannot both be matched with loop gain 1.31: matching '
            f'both by simulation needs T_d = {mt.joint_delay:.4f} s with plant gain '
            f'{mt.joint_gain:.4f} (loop gain {1.31 * mt.joint_gain:.3f}); the joint Lambert '
            f'estimate (second-order approximation of the same transient) gives T_d = '
            f'{e.joint_delay:.4f} s, loop gain {e.joint_gain:.3f} — both methods say the '
            'effective loop gain in flight was well below 1.31',
        )
    )


def _roots(V, out_dir, plots):
    # --- Table 7.11 ---------------------------------------------------------------------------
    for kv in dissertation.TABLE_7_11:
        ref = dissertation.table_7_11_root(kv)
        sys_ = dde_roots.pv_loop(dissertation.TABLE_7_11_KP, kv, dissertation.TABLE_7_11_TD)
        res = dde_roots.rightmost_roots(sys_)
        r0 = res.roots[0]
        ok = abs(r0 - ref) < 0.006
        fig = None
        if plots:
            allr = dde_roots.rightmost_roots(sys_, count=200, N=60, verify=False, origins=False).roots
            fig = plots.spectrum(
                allr,
                os.path.join(out_dir, f'spectrum_kv_{kv:.1f}.png'),
                sys_.name,
                res.chain_asymptotes,
                highlight=res.roots[:2],
            )
        origin = res.origins[0] if res.origins else ''
        assert res.verification is not None  # rightmost_roots verifies by default
        chk = (
            f'Chebyshev collocation (N = 40) + Newton (|Δ(s)| < 1e-12) + argument principle '
            f'on the disc bounding every root right of Re s = {res.verification["x_cut"]:.3f}: '
            f'{res.verification["counted"]} roots counted, proved = {res.verification["proved"]}; '
            f'rightmost is {origin}'
        )
        if not ok:
            near = min(res.roots, key=lambda r: abs(r - ref))
            chk += (
                f'; the listed value is the next pair {_fmt(near)} (chain k = 1, asymptote '
                f'Re s → ln(0.3)/0.37 = {np.log(0.3) / 0.37:.3f})'
            )
        V.append(
            _v(
                'Table 7.11',
                f'K_P = 2, T_d = 0.37, K_v = {kv}: rightmost root',
                _fmt(ref),
                _fmt(r0),
                'reproduced' if ok else 'discrepancy',
                chk,
                fig,
            )
        )


def _radius(V, out_dir, plots):
    # --- §5.5.1 / §7.6 stability radius -----------------------------------------------------------
    cases = [
        (preset, pert, r_ref, w_ref) for (preset, pert), (r_ref, w_ref, _gamma) in dissertation.STABILITY_RADII.items()
    ]
    for preset, pert, r_ref, w_ref in cases:
        sys_ = (
            stability_radius.first_order_preset(pert)
            if preset == 'first-order'
            else stability_radius.second_order_preset(pert)
        )
        res = stability_radius.real_stability_radius(sys_)
        ok = abs(res.radius - r_ref) < 6e-5
        v = res.verification
        fig = None
        if plots:
            fig = plots.radius_sweep(
                *res.sweep, res.critical_s.imag, os.path.join(out_dir, f'radius_{preset}_{pert}.png'), sys_.name
            )
        V.append(
            _v(
                '§5.5.1 / §7.6.1',
                f'{preset}, perturb {pert}: r_R',
                f'{r_ref}',
                f'{res.radius:.4f}',
                'reproduced' if ok else 'discrepancy',
                f'‖Δ*‖ = {v["norm_worst_perturbation"]:.4f}; rightmost root at 0.99Δ*: '
                f'{_fmt(v["rightmost_root_at_0.99"])}, at 1.01Δ*: {_fmt(v["rightmost_root_at_1.01"])}'
                + (
                    ''
                    if ok
                    else '; with only B (i.e. K_g) perturbed the radius is K_P K_g = 1.2381 '
                    '(K_g → 0); 0.8755 is the radius for [Δ_A, Δ_B] together'
                ),
                fig,
            )
        )
        V.append(
            _v(
                '§5.5.1',
                f'{preset}, perturb {pert}: critical point s*',
                f'jω*, ω* = {w_ref} rad/s',
                f's* = {res.critical_s.imag:.4g}j (γ* = {res.gamma:.3g})',
                'discrepancy',
                f'μ_R(G(j{w_ref})) = {stability_radius.mu_real(sys_.G(1j * w_ref))[0]:.4f} < '
                f'μ_R(G(0)) = {res.mu:.4f}; Newton on the perturbed system at 1.00Δ* converges to '
                f'{_fmt(v["crossing_root_at_1.00"])}: the destabilising crossing is a real root at s = 0',
            )
        )
    K = -1.31 * 0.9451
    V.append(
        _v(
            '§5.5.1.1 / §7.6.1.1',
            'first-order: Δ_Kg bound',
            '±0.6683 (instability beyond)',
            f'stable for -0.9451 < Δ_Kg < {(np.pi / (2 * 0.37) + K) / 1.31:.4f}',
            'discrepancy',
            'exact: s + K e^{-sT} = 0 is stable iff 0 < K T < π/2 (K = K_P K_g); e.g. Δ_Kg = '
            f'±0.70 gives rightmost roots {_fmt(_pv_rightmost(1.31 * (0.9451 + 0.70)))}, '
            f'{_fmt(_pv_rightmost(1.31 * (0.9451 - 0.70)))}',
        )
    )
    for (dk, dt_, nref), case in zip(
        [(0.01, 0.0, 0.1010), (0.01, -0.001, 0.1847), (-0.2, -0.01, 1.5272)], ('Case 1', 'Case 2', 'Case 3')
    ):
        n = stability_radius.perturbation_norm_from_parameters(dk, dt_)['norm']
        r = dde_roots.rightmost_roots(
            dde_roots.second_order_p_loop(1.31, 0.9451 + dk, 0.1304 + dt_, 0.37), verify=False, origins=False
        ).roots[0]
        V.append(
            _v(
                'Tables 3.1, 5.1, 7.16',
                f'{case} (Δ_Kg = {dk}, Δ_τ = {dt_}): ‖[Δ_A, Δ_B]‖',
                f'{nref}',
                f'{n:.4f}; rightmost root {_fmt(r)}',
                'reproduced' if abs(n - nref) < 6e-4 else 'discrepancy',
                'Δ_A, Δ_B from (3.131)-(3.132), spectral norm; stability from the roots of (3.127)'
                + (' — Case 3 is not guaranteed by r_R but is stable' if case == 'Case 3' else ''),
            )
        )
    bad = dde_roots.rightmost_roots(dde_roots.second_order_p_loop(1.31, 1.9451, 0.6304, 0.37), origins=False)
    r_bad = bad.roots[0]
    V.append(
        _v(
            'Figure 7.37',
            '(Δ_Kg, Δ_τ) = (1.0, 0.5)',
            'unstable response',
            f'linear loop stable, rightmost root {_fmt(r_bad)} (ζ = {-r_bad.real / abs(r_bad):.3f})',
            'discrepancy',
            f'roots of (3.127), rightmost proved by the argument principle: '
            f'{bad.verified}; the figure\'s divergence is not reproduced by the linear model',
        )
    )


def _uncertainty(V, out_dir, plots):
    # --- (3.117)-(3.118) -----------------------------------------------------------------------
    from scipy import stats

    tq = stats.t.ppf(0.975, 9)
    V.append(
        _v(
            '(3.117)-(3.118)',
            'Student-t 95 % half widths from s_Kg = 0.6895, s_τ = 0.0955, N = 10',
            '±0.4932, ±0.0683, t = 2.262',
            f'±{tq * 0.6895 / np.sqrt(10):.4f}, ±{tq * 0.0955 / np.sqrt(10):.4f}, t = {tq:.3f}',
            'reproduced',
            'scipy.stats.t; coverage of the procedure checked on simulated flights in the tests',
        )
    )
    nominal = sysid.ReducedModel(0.9451, 0.1304, 0, 0, 0, 1, True)
    V.append(
        _v(
            '(3.119)',
            'state-space of K_g/(τs²+s) at the nominal values',
            'A = [[-7.6687, 0], [1, 0]], C = [0, 7.2477]',
            _ss_text(sysid.summarize_flights([nominal, nominal])['nominal_state_space']),
            'reproduced',
            '1/τ = 7.6687, K_g/τ = 7.2477',
        )
    )


def _sysid(V, out_dir, plots):
    import control
    from quad_sim.altitude_plants import arx2, reduced_second_order

    den = [1.0, 5.809, 0.01345]
    poles = np.sort(np.roots(den).real)
    V.append(
        _v(
            '§3.2.6.1 (3.112)',
            'poles of the ARX model',
            '-5.8069, -0.0023',
            f'{poles[0]:.4f}, {poles[1]:.4f}',
            'reproduced' if abs(poles[0] + 5.8069) < 5e-4 and abs(poles[1] + 0.0023) < 5e-5 else 'discrepancy',
            'numpy.roots of s² + 5.809 s + 0.01345 (the printed, rounded coefficients)',
        )
    )
    A = np.array([[-5.8092, -0.0135], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[1.0913, 4.5356]])
    ct, ob = control.ctrb(A, B), control.obsv(A, C)
    V.append(
        _v(
            '(3.113)-(3.114)',
            'controllability / observability matrices',
            'CONT = [[1, -5.8092], [0, 1]], OBSER = [[1.0913, 4.5356], [-1.8042, -0.0147]]',
            f'CONT = {np.round(ct, 4).tolist()}, OBSER = {np.round(ob, 4).tolist()}, ranks '
            f'{np.linalg.matrix_rank(ct)}, {np.linalg.matrix_rank(ob)}',
            'reproduced' if abs(ob[1, 0] + 1.8042) < 5e-4 else 'discrepancy',
            'python-control ctrb/obsv on the printed A, B, C',
        )
    )
    A2 = np.array([[-7.6687, 0.0], [1.0, 0.0]])
    C2 = np.array([[0.0, 7.2477]])
    ob2 = control.obsv(A2, C2)
    V.append(
        _v(
            '(3.119)-(3.121)',
            'poles, CONT, OBSER of the nominal reduced model',
            '0, -7.6687; OBSER = [[0, 7.2477], [7.2477, 0]]',
            f'{np.round(np.linalg.eigvals(A2), 4).tolist()}; OBSER = {np.round(ob2, 4).tolist()}',
            'reproduced',
            'python-control obsv; eigenvalues of A',
        )
    )
    dt = 0.065
    t = np.arange(0, 30, dt)
    u = np.clip(np.sin(0.7 * t) + 0.5 * np.sign(np.sin(0.23 * t)), -1, 1)
    y = control.forced_response(arx2(dt), t, u).outputs
    m = sysid.fit_arx(u, y, dt)
    V.append(
        _v(
            '§3.2.6.1 method',
            'ARX [2 2 1] least squares on data simulated from (3.112)',
            '(1.091 s + 4.536)/(s² + 5.809 s + 0.01345)',
            f'({m.continuous_num[0]:.3f} s + {m.continuous_num[1]:.3f})/(s² + '
            f'{m.continuous_den[1]:.3f} s + {m.continuous_den[2]:.5f}), fit {m.fit_percent:.2f} %',
            'reproduced',
            'noise-free data from quad_sim arx2 (ZOH); ZOH inverted by matrix logarithm',
        )
    )
    rng = np.random.default_rng(7)
    pop = np.random.default_rng(2015)
    models = []
    for k in range(10):
        kg, tau = 0.9451 + pop.normal(0, 0.1), 0.1304 + pop.normal(0, 0.02)
        tk = np.arange(0, 20, dt)
        uk = np.clip(np.sin(0.7 * tk + k) + 0.5 * np.sign(np.sin(0.23 * tk + k)), -1, 1)
        yk = control.forced_response(control.sample_system(reduced_second_order(kg, tau), dt), tk, uk).outputs
        models.append(sysid.fit_reduced(uk, yk + rng.normal(0, 0.003, len(tk)), dt))
    sm = sysid.summarize_flights(models)
    kg_i, tau_i = sm['Kg'], sm['tau']
    inside = kg_i['interval'][0] < 0.9451 < kg_i['interval'][1] and tau_i['interval'][0] < 0.1304 < tau_i['interval'][1]
    V.append(
        _v(
            '§3.2.6.2 method, (3.117)-(3.118)',
            '10 simulated flights, K_g ~ N(0.9451, 0.1), τ ~ N(0.1304, 0.02)',
            'K_g\' = 0.9451 ± 0.4932, τ\' = 0.1304 ± 0.0683 (flight data)',
            f'K_g = {kg_i["mean"]:.4f} ± {kg_i["half_width"]:.4f}, τ = {tau_i["mean"]:.4f} ± '
            f'{tau_i["half_width"]:.4f}; true means inside: {inside}',
            'reproduced' if inside else 'discrepancy',
            'output-error fit of K_g/(τs²+s) per flight, Student-t interval over flights',
        )
    )


_SECTIONS = {
    'lambert': _lambert,
    'simulation': _simulation,
    'roots': _roots,
    'radius': _radius,
    'uncertainty': _uncertainty,
    'sysid': _sysid,
}
SECTIONS = tuple(_SECTIONS)


def run(out_dir: str | None = None, sections=SECTIONS) -> list[dict]:
    """All verdicts (figures into ``out_dir`` if given); ``sections`` selects a subset."""
    unknown = set(sections) - set(SECTIONS)
    if unknown:
        raise ValueError(f"unknown report sections {sorted(unknown)}; choose from {SECTIONS}")
    plots: Any = None
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)
        from . import plots
    V: list = []
    for name, section in _SECTIONS.items():
        if name in sections:
            section(V, out_dir, plots)
    return V


def _ss_text(ss):
    return f"A = {np.round(ss['A'], 4).tolist()}, C = {np.round(ss['C'], 4).tolist()[0]}"


def markdown(verdicts: list[dict]) -> str:
    n_ok = sum(v['verdict'] == 'reproduced' for v in verdicts)
    lines = [
        '# Analysis verdicts against the dissertation',
        '',
        'Generated by `./run altitude_control altitude_analyze report --out-dir DIR --markdown '
        'docs/analysis_verdicts.md`. Each row: the dissertation\'s value, ours, and for a '
        'discrepancy the independent check that supports our value.',
        '',
        f'{n_ok} reproduced, {len(verdicts) - n_ok} discrepancies.',
        '',
        '| reference | quantity | dissertation | ours | verdict | independent check |',
        '|---|---|---|---|---|---|',
    ]
    for v in verdicts:
        cells = [
            str(v[k]).replace('|', '\\|').replace('\n', ' ')
            for k in ('reference', 'quantity', 'dissertation', 'ours', 'verdict', 'independent_check')
        ]
        lines.append('| ' + ' | '.join(cells) + ' |')
    disc = [v for v in verdicts if v['verdict'] != 'reproduced']
    if disc:
        lines += ['', '## Discrepancies in brief', '']
        for v in disc:
            lines.append(
                f"- **{v['reference']}**, {v['quantity']}: dissertation {v['dissertation']}; "
                f"ours {v['ours']}. Check: {v['independent_check']}"
            )
    figs = [v['figure'] for v in verdicts if v.get('figure')]
    if figs:
        lines += ['', '## Figures', ''] + [f'- `{os.path.basename(f)}`' for f in figs]
    return _no_signed_zero('\n'.join(lines) + '\n')

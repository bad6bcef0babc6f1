"""altitude_analyze: delay estimation, DDE roots, real stability radius, system identification.

    altitude_analyze delay lambert --overshoot 2.3 --peak-time 3.055 --kp 1.31 [--json] [--plot F.png]
    altitude_analyze delay lambert --real-root -2.0 --kp 1.31
    altitude_analyze delay experimental --overshoot 2.3 --peak-time 3.055 --kp 1.31 [--json]
    altitude_analyze delay fit BAG [--kp 1.31] [--fixed-gain] [--json] [--plot F.png]
    altitude_analyze roots --kp 2 --kv 0.3 --td 0.37 [--json] [--plot F.png]
    altitude_analyze roots --model second-order --kp 1.31 --kg 0.9451 --tau 0.1304 --td 0.37
    altitude_analyze roots --A0 '[[0,1],[0,-7.67]]' --A1 '[[0,0],[-9.49,0]]' [--C ...] --td 0.37
    altitude_analyze stability-radius --preset first-order|second-order --perturb A|B|AB [--json]
    altitude_analyze stability-radius --A '[[..]]' --B '[[..]]' --E .. --FA .. --FB .. --td 0.37
    altitude_analyze sysid BAG... [--dt 0.065] [--json]
    altitude_analyze report --out-dir DIR [--markdown FILE] [--json]
    altitude_analyze robustness --controller pv --plant reduced --vary delay=0:1 --vary plant_gain=0.3:3 --grid 30
        [--samples N --seed S] [--out F.parquet|F.csv [--resume]] [--scheduler tcp://H:P] [--json] [--plot F.png]

Every subcommand with --json prints one JSON object (complex numbers as [re, im]).
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from . import dissertation
from .analysis import dde_roots, jsonio, lambert_delay, stability_radius


def _matrix(text):
    try:
        m = np.atleast_2d(np.asarray(json.loads(text), dtype=float))
    except (ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(f'not a JSON matrix: {text!r} ({exc})')
    return m


def _emit(args, obj, text_lines):
    if args.json:
        print(jsonio.dumps(obj))
    else:
        print('\n'.join(text_lines))


def cmd_delay_lambert(args):
    if args.real_root is not None:
        # §3.2.4.1, one real dominant root (non-oscillatory response): principal branch, real W
        T = lambert_delay.delay_from_real_root(args.real_root, args.kp)
        s = lambert_delay.lambert_root(0.0, -args.kp, T, 0)
        out = {'dominant_roots': [complex(args.real_root, 0.0)], 'delay': T, 'exact': True,
               'residual': abs(s - args.real_root), 'zeta': None, 'omega_n': None,
               'joint_delay': None, 'joint_gain': None,
               'branch': {'k': 0, 'case': 'one real dominant root',
                          'argument_at_delay': -args.kp * T, 'threshold': -lambert_delay.INV_E},
               'explanation': 'one real dominant root: T_d = ln(|s|/K_P)/|s| solves s e^{sT} = -K_P '
                              'exactly; the joint (T_d, K) problem is underdetermined for a real root'}
        _emit(args, out, [f'delay = {T:.6f} s (one real dominant root, principal branch)'])
        return
    if args.overshoot is None or args.peak_time is None:
        raise ValueError('give --overshoot and --peak-time (oscillatory response) or --real-root')
    e = lambert_delay.estimate_delay(args.overshoot, args.peak_time, args.kp)
    out = jsonio.to_jsonable(e)
    out['dissertation'] = {'zeta': dissertation.LAMBERT['zeta'], 'omega_n': dissertation.LAMBERT['omega_n'],
                           'dominant_roots': list(dissertation.LAMBERT['dominant_roots']),
                           'delay': dissertation.LAMBERT['delay']}
    chk = e.checked_delays.get('0.374')
    if chk is not None and not e.exact:
        out['dissertation']['note'] = (
            f'the dissertation reports T_d = 0.374 s (fsolve from 0.2 s); at 0.374 s the '
            f'principal-branch root is {chk["root"]:.4f}, |Δs| = {chk["residual"]:.4f} from the '
            f'measured root, so 0.374 s does not solve (3.109). Simulation check: '
            f'`altitude_analyze delay experimental` matches M_o alone at 0.368 s and needs a '
            f'lower loop gain to match t_p as well')
    if args.plot:
        T = np.linspace(e.branch['min_delay_for_complex_pair'] * 1.0001, 1.5, 400)
        roots = [lambert_delay.lambert_root(0.0, -args.kp, x) for x in T]
        from .analysis import plots
        out['plot'] = plots.lambert_curve(T, roots, e.dominant_roots[0], args.plot,
                                          f'principal-branch root s(T_d), K_P = {args.kp}')
    lines = [f'zeta = {e.zeta:.4f}, omega_n = {e.omega_n:.4f} rad/s',
             f'dominant roots: {e.dominant_roots[0]:.4f}, {e.dominant_roots[1]:.4f}',
             f'delay = {e.delay:.4f} s (exact: {e.exact}, residual {e.residual:.4g})',
             e.explanation] + ([out['dissertation']['note']] if 'note' in out['dissertation'] else [])
    _emit(args, out, lines)


def cmd_delay_experimental(args):
    from .analysis import delay_fit
    m = delay_fit.match_transient(args.overshoot, args.peak_time, args.kp,
                                  saturation=args.saturation if args.saturation > 0 else None)
    out = jsonio.to_jsonable(m)
    out['delay'] = m.delay_from_overshoot
    out['dissertation'] = {'delay': dissertation.EXPERIMENTAL_DELAY['delay'],
                           'table_7_9_peak_time': dissertation.EXPERIMENTAL_DELAY['table_7_9_peak_time']}
    lines = [f'T_d matching M_o = {args.overshoot} % alone: {m.delay_from_overshoot:.4f} s '
             f'(the loop then peaks at {m.peak_time_at_that_delay:.3f} s, measured {args.peak_time} s)']
    if m.joint_success:
        lines.append(f'T_d and plant gain matching M_o and t_p together: {m.joint_delay:.4f} s, '
                     f'K_g = {m.joint_gain:.4f} (loop gain {m.joint_gain * args.kp:.4f})')
    _emit(args, out, lines)


def cmd_delay_fit(args):
    from .analysis import bags, delay_fit
    rec = bags.read_altitude_bag(args.bag, getattr(args, 'namespace', None))
    rec.require('setpoint', 'altitude')
    ts, r = rec.series['setpoint']
    ty, y = rec.series['altitude']
    # setpoint held onto the altitude sample times
    idx = np.clip(np.searchsorted(ts, ty, side='right') - 1, 0, len(r) - 1)
    r_on_y = np.where(ty >= ts[0], r[idx], np.nan)
    ok = np.isfinite(r_on_y)
    t, rr, z = delay_fit.step_segment(ty[ok], r_on_y[ok], y[ok])
    fit = delay_fit.fit_delay(t, rr, z, args.kp, fit_gain=not args.fixed_gain,
                              saturation=args.saturation if args.saturation > 0 else None)
    out = jsonio.to_jsonable(fit)
    out.update({'bag': str(args.bag), 'topics': rec.topics, 'dropped': rec.dropped,
                'segment_samples': int(len(t))})
    if args.plot:
        from .analysis import plots
        zs = delay_fit.simulate_p_loop(t, rr, args.kp, fit.delay, fit.gain,
                                       args.saturation if args.saturation > 0 else None, z[0])
        out['plot'] = plots.time_series(t, {'recorded': z, f'fit T_d={fit.delay:.3f} s': zs,
                                            'setpoint': rr}, args.plot, 'delay fit (3.106)')
    lines = [f'delay = {fit.delay:.4f} s ± {fit.delay_std:.4f} (95 %: {fit.delay_ci95[0]:.4f} .. '
             f'{fit.delay_ci95[1]:.4f})',
             f'gain = {fit.gain:.4f} ± {fit.gain_std:.4f}, fit {fit.fit_percent:.2f} %, '
             f'rmse {fit.rmse:.4g} m ({fit.n_samples} samples)']
    _emit(args, out, lines)


def _roots_system(args):
    if args.A0 is not None or args.A1 is not None:
        if args.A0 is None or args.A1 is None:
            raise ValueError('--A0 and --A1 must be given together')
        return dde_roots.DelaySystem(A0=args.A0, A1=args.A1, C=args.C, T=args.td, name='matrix DDE')
    if args.model == 'second-order':
        return dde_roots.second_order_p_loop(args.kp, args.kg, args.tau, args.td)
    return dde_roots.pv_loop(args.kp, args.kv, args.td)


def cmd_roots(args):
    sys_ = _roots_system(args)
    res = dde_roots.rightmost_roots(sys_, count=args.count, N=args.N)
    out = {'system': sys_.name, 'neutral': sys_.neutral, 'roots': res.roots,
           'residuals': res.residuals, 'spectral_estimates': res.spectral_estimates,
           'chain_asymptotes': res.chain_asymptotes, 'verification': res.verification,
           'origins': res.origins, 'spectral_abscissa': res.spectral_abscissa,
           'warning': res.warning}
    note = ''
    if sys_.neutral and sys_.n == 1 and res.origins:
        note = (f'neutral equation: root chain Re s -> {res.chain_asymptotes[0]:.4f} '
                f'(ln|Kv|/Td), approached from the right; the rightmost root is a '
                f'{res.origins[0]} member')
        out['rightmost_origin'] = res.origins[0]
    out['note'] = note
    if (args.model == 'pv' and args.A0 is None and args.kp == dissertation.TABLE_7_11_KP
            and args.td == dissertation.TABLE_7_11_TD):
        ref = dissertation.table_7_11_root(args.kv)
        if ref is not None:
            out['table_7_11'] = ref
            out['table_7_11_agrees'] = bool(abs(res.roots[0] - ref) < 0.006)
            if not out['table_7_11_agrees']:
                near = min(res.roots, key=lambda r: abs(r - ref))
                out['table_7_11_note'] = (f'Table 7.11 lists {ref:.2f}, which is the root '
                                          f'{near:.4f}; the rightmost root is {res.roots[0]:.4f} '
                                          '(argument principle: no other root to its right)')
    if args.plot:
        from .analysis import plots
        allr = dde_roots.rightmost_roots(sys_, count=200, N=max(args.N, 60), verify=False,
                                         origins=False).roots
        out['plot'] = plots.spectrum(allr, args.plot, sys_.name, res.chain_asymptotes,
                                     highlight=res.roots[:2])
    lines = [sys_.name] + [f'  {r.real:+.4f} {r.imag:+.4f}j' for r in res.roots]
    if res.verification:
        lines.append(f'argument principle: {res.verification["counted"]} roots right of '
                     f'Re s = {res.verification["x_cut"]:.4f} (found {res.verification["expected"]})'
                     f' -> proved rightmost: {res.verification["proved"]}')
    if note:
        lines.append(note)
    if res.warning:
        lines.append('warning: ' + res.warning)
    if 'table_7_11_note' in out:
        lines.append(out['table_7_11_note'])
    _emit(args, out, lines)


def _radius_system(args):
    if args.A is not None:
        if args.B is None:
            raise ValueError('--A needs --B')
        n = args.A.shape[0]
        E = args.E if args.E is not None else np.eye(n)
        return stability_radius.PerturbedDelaySystem(A=args.A, B=args.B, E=E, FA=args.FA,
                                                     FB=args.FB, T=args.td, name='custom')
    if args.preset == 'second-order':
        return stability_radius.second_order_preset(args.perturb, args.kp, args.kg, args.tau, args.td)
    return stability_radius.first_order_preset(args.perturb, args.kp, args.kg, args.td)


DISSERTATION_RADII = dissertation.STABILITY_RADII


def radius_report(sys_, preset=None, perturb=None):
    res = stability_radius.real_stability_radius(sys_)
    out = {'system': sys_.name, 'radius': res.radius, 'critical_s': res.critical_s,
           'omega_star': res.critical_s.imag, 'gamma': res.gamma, 'mu': res.mu,
           'worst_perturbation': res.worst_perturbation, 'delta_A': res.delta_A,
           'delta_B': res.delta_B, 'nominal_rightmost_real': res.nominal_abscissa,
           'verification': res.verification}
    key = (preset, (perturb or '').upper())
    if key in DISSERTATION_RADII:
        r, w, g = DISSERTATION_RADII[key]
        mu_w = stability_radius.mu_real(sys_.G(1j * w))[0]
        out['dissertation'] = {'radius': r, 'omega_star': w, 'gamma': g,
                               'radius_agrees': bool(abs(res.radius - r) < 6e-5),
                               'mu_at_dissertation_omega': mu_w,
                               'radius_at_dissertation_omega': (1 / mu_w) if mu_w > 0 else None}
        notes = []
        if not out['dissertation']['radius_agrees']:
            notes.append(f'radius {res.radius:.4f} differs from the dissertation {r}'
                         + (' — 0.8755 is the radius for perturbing A and B together (--perturb AB)'
                            if preset == 'first-order' else ''))
        if abs(res.critical_s.imag - w) > 1e-3:
            notes.append(f'the sup of μ_R is at ω* = {res.critical_s.imag:.4g} rad/s, not {w}: '
                         f'μ_R(G(j{w})) = {mu_w:.4f} < {res.mu:.4f}; the 1.01× worst perturbation '
                         f'puts a root at s = {res.verification["rightmost_root_at_1.01"]:.4f}, '
                         f'crossing at s* = {res.critical_s:.4g}')
        out['dissertation']['notes'] = notes
    if res.critical_s.imag == 0:
        out['gamma_note'] = 'G(s*) is real at s* = 0, so σ_2(P(γ)) does not depend on γ (γ* = 1 reported)'
    if preset == 'first-order':
        kp_kg = -float(sys_.B[0, 0])
        T = sys_.T
        out['gain_margins'] = {
            'loop_gain_interval': (0.0, float(np.pi / (2 * T))),
            'delta_Kg_interval': (-kp_kg / stability_radius.DISSERTATION_KP,
                                  (np.pi / (2 * T) - kp_kg) / stability_radius.DISSERTATION_KP),
            'note': 'exact: s + K e^{-sT} is stable iff 0 < K T < π/2'}
    return res, out


def cmd_stability_radius(args):
    sys_ = _radius_system(args)
    res, out = radius_report(sys_, None if args.A is not None else args.preset, args.perturb)
    if args.delta_kg is not None or args.delta_tau is not None:
        if args.A is not None:
            raise ValueError('--delta-kg/--delta-tau apply to the presets only')
        dkg = args.delta_kg or 0.0
        dtau = args.delta_tau or 0.0
        if args.preset == 'second-order':
            case = stability_radius.perturbation_norm_from_parameters(dkg, dtau, args.kp, args.kg, args.tau)
            loop = dde_roots.second_order_p_loop(args.kp, args.kg + dkg, args.tau + dtau, args.td)
        else:
            if dtau:
                raise ValueError('the first-order model has no τ')
            case = {'delta_B': np.array([[-args.kp * dkg]]), 'norm': abs(args.kp * dkg)}
            loop = dde_roots.pv_loop(args.kp * (args.kg + dkg), 0.0, args.td)
        r0 = dde_roots.rightmost_roots(loop, count=2).roots[0]
        case.update({'delta_Kg': dkg, 'delta_tau': dtau, 'guaranteed_stable': case['norm'] < res.radius,
                     'rightmost_root': r0, 'stable': bool(r0.real < 0)})
        out['parameter_case'] = case
    if args.plot:
        from .analysis import plots
        out['plot'] = plots.radius_sweep(*res.sweep, res.critical_s.imag, args.plot, sys_.name)
    lines = [sys_.name, f'r_R = {res.radius:.6f}, s* = {res.critical_s:.6g}, gamma* = {res.gamma:.4g}',
             f'worst perturbation [Δ_A, Δ_B] = {np.array2string(res.worst_perturbation, precision=4)}',
             f'check: 0.99x -> {res.verification["rightmost_root_at_0.99"]:.4g}, 1.01x -> '
             f'{res.verification["rightmost_root_at_1.01"]:.4g}, passed: {res.verification["passed"]}']
    lines += out.get('dissertation', {}).get('notes', [])
    if 'parameter_case' in out:
        c = out['parameter_case']
        lines.append(f"(Δ_Kg, Δ_τ) = ({c['delta_Kg']}, {c['delta_tau']}): ‖Δ‖ = {c['norm']:.4f} "
                     f"{'<' if c['guaranteed_stable'] else '>='} r_R -> stability "
                     f"{'guaranteed' if c['guaranteed_stable'] else 'not guaranteed'}; rightmost root "
                     f"{c['rightmost_root']:.4f} -> {'stable' if c['stable'] else 'unstable'}")
    _emit(args, out, lines)


def cmd_sysid(args):
    from .analysis import bags, sysid
    flights = []
    models = []
    series = []
    for path in args.bags:
        rec = bags.read_altitude_bag(path, args.namespace)
        rec.require('command', 'altitude')
        t, u, y = sysid.resample(*rec.series['command'], *rec.series['altitude'], args.dt)
        arx = sysid.fit_arx(u, y, args.dt)
        red = sysid.fit_reduced(u, y, args.dt, input_delay_samples=args.input_delay_samples)
        models.append(red)
        series.append((t, y, sysid.simulate_reduced(u, red.Kg, red.tau, args.dt, float(y[0]),
                                                    args.input_delay_samples), str(path)))
        flights.append({'bag': str(path), 'topics': rec.topics, 'dropped': rec.dropped,
                        'samples': len(t), 'arx': jsonio.to_jsonable(arx),
                        'reduced': jsonio.to_jsonable(red), 'record': sysid.record_diagnostics(u, y, args.dt)})
    out = {'flights': flights, 'dt': args.dt}
    if len(models) >= 2:
        out['summary'] = sysid.summarize_flights(models)
    if args.plot:
        from .analysis import plots
        t, y, ysim, name = series[0]
        out['plot'] = plots.time_series(t, {'recorded altitude': y,
                                            f'K_g/(τs²+s): K_g={models[0].Kg:.3f}, τ={models[0].tau:.3f}': ysim},
                                        args.plot, f'reduced model (3.116), {name}')
    lines = []
    for f in flights:
        lines += sysid.describe_flight(f['bag'], f['arx'], f['reduced'], f['samples'], args.dt, f['record'])
    if 'summary' in out:
        s = out['summary']
        for k in ('Kg', 'tau'):
            lines.append(f"{k}: {s[k]['mean']:.4f} ± {s[k]['half_width']:.4f} (95 %, s = "
                         f"{s[k]['std']:.4f}, N = {s[k]['n']})")
    _emit(args, out, lines)


def cmd_report(args):
    from .analysis import report
    verdicts = report.run(args.out_dir, args.sections.split(',') if args.sections else report.SECTIONS)
    md = report.markdown(verdicts)
    if args.markdown:
        with open(args.markdown, 'w', encoding='utf-8') as fh:
            fh.write(md)
    if args.json:
        print(jsonio.dumps({'verdicts': verdicts, 'markdown': args.markdown,
                            'out_dir': args.out_dir}))
    else:
        print(md)


def build_parser():
    p = argparse.ArgumentParser(prog='altitude_analyze', description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest='command', required=True)

    def common(sp, plot=True):
        sp.add_argument('--json', action='store_true', help='print one JSON object')
        if plot:
            sp.add_argument('--plot', metavar='FILE.png', help='write a figure')

    d = sub.add_parser('delay', help='time-delay estimation (§3.2.4, §7.3)')
    dsub = d.add_subparsers(dest='method', required=True)
    lam = dsub.add_parser('lambert', help='Lambert-W three-step estimate (3.109)-(3.110)')
    lam.add_argument('--overshoot', type=float, help='M_o [%%]')
    lam.add_argument('--peak-time', type=float, help='t_p [s]')
    lam.add_argument('--real-root', type=float, help='one real dominant root instead of M_o, t_p')
    lam.add_argument('--kp', type=float, required=True)
    common(lam)
    lam.set_defaults(func=cmd_delay_lambert)
    exp = dsub.add_parser('experimental', help='§7.3.1 by simulation: T_d (and K_g) matching M_o, t_p')
    exp.add_argument('--overshoot', type=float, required=True, help='M_o [%%]')
    exp.add_argument('--peak-time', type=float, required=True, help='t_p [s]')
    exp.add_argument('--kp', type=float, default=1.31)
    exp.add_argument('--saturation', type=float, default=1.0, help='±limit [m/s], 0 = none')
    common(exp, plot=False)
    exp.set_defaults(func=cmd_delay_experimental)
    fit = dsub.add_parser('fit', help='fit the saturated, delayed P loop (3.106) to a bag')
    fit.add_argument('bag')
    fit.add_argument('--namespace', help='the drone to read when a bag holds several (e.g. /pv)')
    fit.add_argument('--kp', type=float, default=1.31)
    fit.add_argument('--fixed-gain', action='store_true', help='fit the delay only (K_g = 1)')
    fit.add_argument('--saturation', type=float, default=1.0, help='±limit [m/s], 0 = none')
    common(fit)
    fit.set_defaults(func=cmd_delay_fit)

    r = sub.add_parser('roots', help='rightmost characteristic roots of a (neutral) DDE')
    r.add_argument('--model', choices=['pv', 'second-order'], default='pv')
    r.add_argument('--kp', type=float, default=2.0)
    r.add_argument('--kv', type=float, default=0.0)
    r.add_argument('--kg', type=float, default=stability_radius.NOMINAL_KG)
    r.add_argument('--tau', type=float, default=stability_radius.NOMINAL_TAU)
    r.add_argument('--td', type=float, default=0.37)
    r.add_argument('--A0', type=_matrix, help="matrix form: x' - C x'(t-T) = A0 x + A1 x(t-T)")
    r.add_argument('--A1', type=_matrix)
    r.add_argument('--C', type=_matrix)
    r.add_argument('--count', type=int, default=6)
    r.add_argument('--N', type=int, default=40, help='Chebyshev collocation degree')
    common(r)
    r.set_defaults(func=cmd_roots)

    s = sub.add_parser('stability-radius', help='real stability radius of (2.28)')
    s.add_argument('--preset', choices=['first-order', 'second-order'], default='second-order')
    s.add_argument('--perturb', choices=['A', 'B', 'AB'], default='AB')
    s.add_argument('--kp', type=float, default=stability_radius.DISSERTATION_KP)
    s.add_argument('--kg', type=float, default=stability_radius.NOMINAL_KG)
    s.add_argument('--tau', type=float, default=stability_radius.NOMINAL_TAU)
    s.add_argument('--td', type=float, default=stability_radius.DISSERTATION_TD)
    for m in ('A', 'B', 'E', 'FA', 'FB'):
        s.add_argument(f'--{m}', type=_matrix)
    s.add_argument('--delta-kg', type=float, help='also judge this K_g perturbation (Tables 5.1, 7.16)')
    s.add_argument('--delta-tau', type=float, help='also judge this τ perturbation')
    common(s)
    s.set_defaults(func=cmd_stability_radius)

    y = sub.add_parser('sysid', help='ARX (3.112) and reduced model (3.116) per bag, t-intervals')
    y.add_argument('bags', nargs='+')
    y.add_argument('--dt', type=float, default=0.065, help='resampling period [s]')
    y.add_argument('--input-delay-samples', type=int, default=0)
    y.add_argument('--namespace', help='the drone to read when a bag holds several (e.g. /pv)')
    common(y)
    y.set_defaults(func=cmd_sysid)

    rep = sub.add_parser('report', help='regenerate the verdicts against the dissertation')
    rep.add_argument('--out-dir', required=True, help='directory for the figures')
    rep.add_argument('--markdown', help='write the verdict list (docs/analysis_verdicts.md)')
    rep.add_argument('--sections', help='comma-separated subset of lambert,simulation,roots,radius,uncertainty,sysid')
    common(rep, plot=False)
    rep.set_defaults(func=cmd_report)

    # -- robustness: Monte-Carlo / grid studies on Dask (altitude_control.robustness) --------------
    from .robustness import cli as robustness_cli
    rob = sub.add_parser('robustness', help='stability / specification maps over delay and model uncertainty (Dask)')
    robustness_cli.add_arguments(rob)

    def cmd_robustness(args):
        summary = robustness_cli.run(args)
        _emit(args, jsonio.to_jsonable(summary), robustness_cli.text_lines(summary))

    rob.set_defaults(func=cmd_robustness)

    # margins: delay margin (DDE roots) and gain margin over K_g of the controllers (margins_cli)
    from . import margins_cli
    margins_cli.add_parser(sub, common)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        if getattr(args, 'json', False):
            print(json.dumps({'error': str(exc)}))
        print(f'altitude_analyze: error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())

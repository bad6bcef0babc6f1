"""``altitude_analyze delay lambert|experimental|fit``: time-delay estimation (§3.2.4, §7.3)."""

from __future__ import annotations

import numpy as np

from ... import dissertation
from ...analysis import jsonio, lambert_delay
from ..common import add_output_options, emit


def cmd_delay_lambert(args):
    if args.real_root is not None:
        # §3.2.4.1, one real dominant root (non-oscillatory response): principal branch, real W
        T = lambert_delay.delay_from_real_root(args.real_root, args.kp)
        s = lambert_delay.lambert_root(0.0, -args.kp, T, 0)
        out = {
            'dominant_roots': [complex(args.real_root, 0.0)],
            'delay': T,
            'exact': True,
            'residual': abs(s - args.real_root),
            'zeta': None,
            'omega_n': None,
            'joint_delay': None,
            'joint_gain': None,
            'branch': {
                'k': 0,
                'case': 'one real dominant root',
                'argument_at_delay': -args.kp * T,
                'threshold': -lambert_delay.INV_E,
            },
            'explanation': 'one real dominant root: T_d = ln(|s|/K_P)/|s| solves s e^{sT} = -K_P '
            'exactly; the joint (T_d, K) problem is underdetermined for a real root',
        }
        emit(args, out, [f'delay = {T:.6f} s (one real dominant root, principal branch)'])
        return
    if args.overshoot is None or args.peak_time is None:
        raise ValueError('give --overshoot and --peak-time (oscillatory response) or --real-root')
    e = lambert_delay.estimate_delay(args.overshoot, args.peak_time, args.kp)
    out = jsonio.to_jsonable(e)
    out['dissertation'] = {
        'zeta': dissertation.LAMBERT['zeta'],
        'omega_n': dissertation.LAMBERT['omega_n'],
        'dominant_roots': list(dissertation.LAMBERT_DOMINANT_ROOTS),
        'delay': dissertation.LAMBERT['delay'],
    }
    chk = e.checked_delays.get('0.374')
    if chk is not None and not e.exact:
        out['dissertation']['note'] = (
            f'the dissertation reports T_d = 0.374 s (fsolve from 0.2 s); at 0.374 s the '
            f'principal-branch root is {chk["root"]:.4f}, |Δs| = {chk["residual"]:.4f} from the '
            f'measured root, so 0.374 s does not solve (3.109). Simulation check: '
            f'`altitude_analyze delay experimental` matches M_o alone at 0.368 s and needs a '
            f'lower loop gain to match t_p as well'
        )
    if args.plot:
        delays = np.linspace(e.branch['min_delay_for_complex_pair'] * 1.0001, 1.5, 400)
        roots = [lambert_delay.lambert_root(0.0, -args.kp, x) for x in delays]
        from ...analysis import plots

        out['plot'] = plots.lambert_curve(
            delays, roots, e.dominant_roots[0], args.plot, f'principal-branch root s(T_d), K_P = {args.kp}'
        )
    lines = [
        f'zeta = {e.zeta:.4f}, omega_n = {e.omega_n:.4f} rad/s',
        f'dominant roots: {e.dominant_roots[0]:.4f}, {e.dominant_roots[1]:.4f}',
        f'delay = {e.delay:.4f} s (exact: {e.exact}, residual {e.residual:.4g})',
        e.explanation,
    ] + ([out['dissertation']['note']] if 'note' in out['dissertation'] else [])
    emit(args, out, lines)


def cmd_delay_experimental(args):
    from ...analysis import delay_fit

    m = delay_fit.match_transient(
        args.overshoot, args.peak_time, args.kp, saturation=args.saturation if args.saturation > 0 else None
    )
    out = jsonio.to_jsonable(m)
    out['delay'] = m.delay_from_overshoot
    out['dissertation'] = {
        'delay': dissertation.EXPERIMENTAL_DELAY['delay'],
        'table_7_9_peak_time': dissertation.EXPERIMENTAL_DELAY['table_7_9_peak_time'],
    }
    lines = [
        f'T_d matching M_o = {args.overshoot} % alone: {m.delay_from_overshoot:.4f} s '
        f'(the loop then peaks at {m.peak_time_at_that_delay:.3f} s, measured {args.peak_time} s)'
    ]
    if m.joint_success:
        lines.append(
            f'T_d and plant gain matching M_o and t_p together: {m.joint_delay:.4f} s, '
            f'K_g = {m.joint_gain:.4f} (loop gain {m.joint_gain * args.kp:.4f})'
        )
    emit(args, out, lines)


def cmd_delay_fit(args):
    from ...analysis import bags, delay_fit

    rec = bags.read_altitude_bag(args.bag, getattr(args, 'namespace', None))
    rec.require('setpoint', 'altitude')
    ts, r = rec.series['setpoint']
    ty, y = rec.series['altitude']
    # setpoint held onto the altitude sample times
    idx = np.clip(np.searchsorted(ts, ty, side='right') - 1, 0, len(r) - 1)
    r_on_y = np.where(ty >= ts[0], r[idx], np.nan)
    ok = np.isfinite(r_on_y)
    t, rr, z = delay_fit.step_segment(ty[ok], r_on_y[ok], y[ok])
    fit = delay_fit.fit_delay(
        t, rr, z, args.kp, fit_gain=not args.fixed_gain, saturation=args.saturation if args.saturation > 0 else None
    )
    out = jsonio.to_jsonable(fit)
    out.update({'bag': str(args.bag), 'topics': rec.topics, 'dropped': rec.dropped, 'segment_samples': int(len(t))})
    if args.plot:
        from ...analysis import plots

        zs = delay_fit.simulate_p_loop(
            t, rr, args.kp, fit.delay, fit.gain, args.saturation if args.saturation > 0 else None, z[0]
        )
        out['plot'] = plots.time_series(
            t, {'recorded': z, f'fit T_d={fit.delay:.3f} s': zs, 'setpoint': rr}, args.plot, 'delay fit (3.106)'
        )
    lines = [
        f'delay = {fit.delay:.4f} s ± {fit.delay_std:.4f} (95 %: {fit.delay_ci95[0]:.4f} .. {fit.delay_ci95[1]:.4f})',
        f'gain = {fit.gain:.4f} ± {fit.gain_std:.4f}, fit {fit.fit_percent:.2f} %, '
        f'rmse {fit.rmse:.4g} m ({fit.n_samples} samples)',
    ]
    emit(args, out, lines)


def add_parser(sub) -> None:
    """Register ``delay`` and its methods."""
    d = sub.add_parser('delay', help='time-delay estimation (§3.2.4, §7.3)')
    dsub = d.add_subparsers(dest='method', required=True)
    lam = dsub.add_parser('lambert', help='Lambert-W three-step estimate (3.109)-(3.110)')
    lam.add_argument('--overshoot', type=float, help='M_o [%%]')
    lam.add_argument('--peak-time', type=float, help='t_p [s]')
    lam.add_argument('--real-root', type=float, help='one real dominant root instead of M_o, t_p')
    lam.add_argument('--kp', type=float, required=True)
    add_output_options(lam)
    lam.set_defaults(func=cmd_delay_lambert)
    exp = dsub.add_parser('experimental', help='§7.3.1 by simulation: T_d (and K_g) matching M_o, t_p')
    exp.add_argument('--overshoot', type=float, required=True, help='M_o [%%]')
    exp.add_argument('--peak-time', type=float, required=True, help='t_p [s]')
    exp.add_argument('--kp', type=float, default=1.31)
    exp.add_argument('--saturation', type=float, default=1.0, help='±limit [m/s], 0 = none')
    add_output_options(exp, plot=False)
    exp.set_defaults(func=cmd_delay_experimental)
    fit = dsub.add_parser('fit', help='fit the saturated, delayed P loop (3.106) to a bag')
    fit.add_argument('bag')
    fit.add_argument('--namespace', help='the drone to read when a bag holds several (e.g. /pv)')
    fit.add_argument('--kp', type=float, default=1.31)
    fit.add_argument('--fixed-gain', action='store_true', help='fit the delay only (K_g = 1)')
    fit.add_argument('--saturation', type=float, default=1.0, help='±limit [m/s], 0 = none')
    add_output_options(fit)
    fit.set_defaults(func=cmd_delay_fit)

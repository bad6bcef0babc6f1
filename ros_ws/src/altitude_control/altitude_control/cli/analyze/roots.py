"""``altitude_analyze roots``: rightmost characteristic roots of a (neutral) DDE (Table 7.11)."""

from __future__ import annotations

from ... import dissertation
from ...analysis import dde_roots, stability_radius
from ..common import add_output_options, emit, json_matrix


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
    out = {
        'system': sys_.name,
        'neutral': sys_.neutral,
        'roots': res.roots,
        'residuals': res.residuals,
        'spectral_estimates': res.spectral_estimates,
        'chain_asymptotes': res.chain_asymptotes,
        'verification': res.verification,
        'origins': res.origins,
        'spectral_abscissa': res.spectral_abscissa,
        'warning': res.warning,
    }
    note = ''
    if sys_.neutral and sys_.n == 1 and res.origins:
        note = (
            f'neutral equation: root chain Re s -> {res.chain_asymptotes[0]:.4f} '
            f'(ln|Kv|/Td), approached from the right; the rightmost root is a '
            f'{res.origins[0]} member'
        )
        out['rightmost_origin'] = res.origins[0]
    out['note'] = note
    if (
        args.model == 'pv'
        and args.A0 is None
        and args.kp == dissertation.TABLE_7_11_KP
        and args.td == dissertation.TABLE_7_11_TD
    ):
        ref = dissertation.table_7_11_root(args.kv)
        if ref is not None:
            out['table_7_11'] = ref
            out['table_7_11_agrees'] = bool(abs(res.roots[0] - ref) < 0.006)
            if not out['table_7_11_agrees']:
                near = min(res.roots, key=lambda r: abs(r - ref))
                out['table_7_11_note'] = (
                    f'Table 7.11 lists {ref:.2f}, which is the root '
                    f'{near:.4f}; the rightmost root is {res.roots[0]:.4f} '
                    '(argument principle: no other root to its right)'
                )
    if args.plot:
        from ...analysis import plots

        allr = dde_roots.rightmost_roots(sys_, count=200, N=max(args.N, 60), verify=False, origins=False).roots
        out['plot'] = plots.spectrum(allr, args.plot, sys_.name, res.chain_asymptotes, highlight=res.roots[:2])
    lines = [sys_.name] + [f'  {r.real:+.4f} {r.imag:+.4f}j' for r in res.roots]
    if res.verification:
        lines.append(
            f'argument principle: {res.verification["counted"]} roots right of '
            f'Re s = {res.verification["x_cut"]:.4f} (found {res.verification["expected"]})'
            f' -> proved rightmost: {res.verification["proved"]}'
        )
    if note:
        lines.append(note)
    if res.warning:
        lines.append('warning: ' + res.warning)
    if 'table_7_11_note' in out:
        lines.append(out['table_7_11_note'])
    emit(args, out, lines)


def add_parser(sub) -> None:
    """Register ``roots``."""
    r = sub.add_parser('roots', help='rightmost characteristic roots of a (neutral) DDE')
    r.add_argument('--model', choices=['pv', 'second-order'], default='pv')
    r.add_argument('--kp', type=float, default=2.0)
    r.add_argument('--kv', type=float, default=0.0)
    r.add_argument('--kg', type=float, default=stability_radius.NOMINAL_KG)
    r.add_argument('--tau', type=float, default=stability_radius.NOMINAL_TAU)
    r.add_argument('--td', type=float, default=0.37)
    r.add_argument('--A0', type=json_matrix, help="matrix form: x' - C x'(t-T) = A0 x + A1 x(t-T)")
    r.add_argument('--A1', type=json_matrix)
    r.add_argument('--C', type=json_matrix)
    r.add_argument('--count', type=int, default=6)
    r.add_argument('--N', type=int, default=40, help='Chebyshev collocation degree')
    add_output_options(r)
    r.set_defaults(func=cmd_roots)

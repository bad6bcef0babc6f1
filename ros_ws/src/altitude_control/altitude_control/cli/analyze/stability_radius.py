"""``altitude_analyze stability-radius``: real stability radius of (2.28) (§5.5.1, §7.6)."""

from __future__ import annotations

import numpy as np

from ... import dissertation
from ...analysis import dde_roots, stability_radius
from ..common import add_output_options, emit, json_matrix


def _radius_system(args):
    if args.A is not None:
        if args.B is None:
            raise ValueError('--A needs --B')
        n = args.A.shape[0]
        E = args.E if args.E is not None else np.eye(n)
        return stability_radius.PerturbedDelaySystem(
            A=args.A, B=args.B, E=E, FA=args.FA, FB=args.FB, T=args.td, name='custom'
        )
    if args.preset == 'second-order':
        return stability_radius.second_order_preset(args.perturb, args.kp, args.kg, args.tau, args.td)
    return stability_radius.first_order_preset(args.perturb, args.kp, args.kg, args.td)


DISSERTATION_RADII = dissertation.STABILITY_RADII


def radius_report(sys_, preset=None, perturb=None):
    res = stability_radius.real_stability_radius(sys_)
    out = {
        'system': sys_.name,
        'radius': res.radius,
        'critical_s': res.critical_s,
        'omega_star': res.critical_s.imag,
        'gamma': res.gamma,
        'mu': res.mu,
        'worst_perturbation': res.worst_perturbation,
        'delta_A': res.delta_A,
        'delta_B': res.delta_B,
        'nominal_rightmost_real': res.nominal_abscissa,
        'verification': res.verification,
    }
    key = (preset, (perturb or '').upper())
    if key in DISSERTATION_RADII:
        r, w, g = DISSERTATION_RADII[key]
        mu_w = stability_radius.mu_real(sys_.G(1j * w))[0]
        out['dissertation'] = {
            'radius': r,
            'omega_star': w,
            'gamma': g,
            'radius_agrees': bool(abs(res.radius - r) < 6e-5),
            'mu_at_dissertation_omega': mu_w,
            'radius_at_dissertation_omega': (1 / mu_w) if mu_w > 0 else None,
        }
        notes = []
        if not out['dissertation']['radius_agrees']:
            notes.append(
                f'radius {res.radius:.4f} differs from the dissertation {r}'
                + (
                    ' — 0.8755 is the radius for perturbing A and B together (--perturb AB)'
                    if preset == 'first-order'
                    else ''
                )
            )
        if abs(res.critical_s.imag - w) > 1e-3:
            notes.append(
                f'the sup of μ_R is at ω* = {res.critical_s.imag:.4g} rad/s, not {w}: '
                f'μ_R(G(j{w})) = {mu_w:.4f} < {res.mu:.4f}; the 1.01× worst perturbation '
                f'puts a root at s = {res.verification["rightmost_root_at_1.01"]:.4f}, '
                f'crossing at s* = {res.critical_s:.4g}'
            )
        out['dissertation']['notes'] = notes
    if res.critical_s.imag == 0:
        out['gamma_note'] = 'G(s*) is real at s* = 0, so σ_2(P(γ)) does not depend on γ (γ* = 1 reported)'
    if preset == 'first-order':
        kp_kg = -float(sys_.B[0, 0])
        T = sys_.T
        out['gain_margins'] = {
            'loop_gain_interval': (0.0, float(np.pi / (2 * T))),
            'delta_Kg_interval': (
                -kp_kg / stability_radius.DISSERTATION_KP,
                (np.pi / (2 * T) - kp_kg) / stability_radius.DISSERTATION_KP,
            ),
            'note': 'exact: s + K e^{-sT} is stable iff 0 < K T < π/2',
        }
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
        case.update(
            {
                'delta_Kg': dkg,
                'delta_tau': dtau,
                'guaranteed_stable': case['norm'] < res.radius,
                'rightmost_root': r0,
                'stable': bool(r0.real < 0),
            }
        )
        out['parameter_case'] = case
    if args.plot:
        from ...analysis import plots

        omegas, mus = res.sweep
        out['plot'] = plots.radius_sweep(omegas, mus, res.critical_s.imag, args.plot, sys_.name)
    lines = [
        sys_.name,
        f'r_R = {res.radius:.6f}, s* = {res.critical_s:.6g}, gamma* = {res.gamma:.4g}',
        f'worst perturbation [Δ_A, Δ_B] = {np.array2string(res.worst_perturbation, precision=4)}',
        f'check: 0.99x -> {res.verification["rightmost_root_at_0.99"]:.4g}, 1.01x -> '
        f'{res.verification["rightmost_root_at_1.01"]:.4g}, passed: {res.verification["passed"]}',
    ]
    lines += out.get('dissertation', {}).get('notes', [])
    if 'parameter_case' in out:
        c = out['parameter_case']
        lines.append(
            f"(Δ_Kg, Δ_τ) = ({c['delta_Kg']}, {c['delta_tau']}): ‖Δ‖ = {c['norm']:.4f} "
            f"{'<' if c['guaranteed_stable'] else '>='} r_R -> stability "
            f"{'guaranteed' if c['guaranteed_stable'] else 'not guaranteed'}; rightmost root "
            f"{c['rightmost_root']:.4f} -> {'stable' if c['stable'] else 'unstable'}"
        )
    emit(args, out, lines)


def add_parser(sub) -> None:
    """Register ``stability-radius``."""
    s = sub.add_parser('stability-radius', help='real stability radius of (2.28)')
    s.add_argument('--preset', choices=['first-order', 'second-order'], default='second-order')
    s.add_argument('--perturb', choices=['A', 'B', 'AB'], default='AB')
    s.add_argument('--kp', type=float, default=stability_radius.DISSERTATION_KP)
    s.add_argument('--kg', type=float, default=stability_radius.NOMINAL_KG)
    s.add_argument('--tau', type=float, default=stability_radius.NOMINAL_TAU)
    s.add_argument('--td', type=float, default=stability_radius.DISSERTATION_TD)
    for m in ('A', 'B', 'E', 'FA', 'FB'):
        s.add_argument(f'--{m}', type=json_matrix)
    s.add_argument('--delta-kg', type=float, help='also judge this K_g perturbation (Tables 5.1, 7.16)')
    s.add_argument('--delta-tau', type=float, help='also judge this τ perturbation')
    add_output_options(s)
    s.set_defaults(func=cmd_stability_radius)

"""``altitude_design simulate``: the sampled-data closed loop with delay and saturation (closed_loop.simulate)."""

from __future__ import annotations

import numpy as np

from ... import closed_loop, controllers, design
from ...analysis import jsonio
from ..common import parse_complex_list, parse_float_list
from .shared import (
    METRIC_KEYS,
    add_design_options,
    feedback_gains,
    input_label,
    plot_response,
    poles_json,
    print_summary,
)


def build_controller(args):
    """A controller from the ``simulate`` options (defaults: the node's, see node_defaults)."""
    from ...node_defaults import DEFAULTS, controller_from_parameters

    kind = args.controller
    if args.poles is not None or args.q is not None:
        if kind not in ('pv', 'lqr', 'p'):
            raise ValueError('--poles/--q design gains for p, pv or lqr only')
        plant = design.plant_model(args.design_plant or args.plant)
        if args.poles is not None:
            K = design.pole_placement_gains(plant, args.poles)
        else:
            K, _ = design.lqr_gains(plant, np.diag(args.q), args.r)
        if kind == 'p':
            if len(K) != 1:
                raise ValueError('a P design needs a first-order design plant (--design-plant first_order)')
            args.kp = float(K[0])
        else:
            if len(K) != 2:
                raise ValueError('a PV/LQR design needs a second-order design plant')
            args.kp, args.kv = float(K[0]), float(K[1])
    p = dict(DEFAULTS, controller=kind, sample_time=args.ts)
    limit = args.saturation if args.saturation is not None else design.PLANT_INPUT_LIMITS[args.plant]
    p['output_limit'] = limit if limit > 0 else 1e9
    if args.wf is not None:
        p['filter.natural_frequency'] = args.wf
    if args.xi_f is not None:
        p['filter.damping'] = args.xi_f
    if args.wn is not None:
        p['reference_model.natural_frequency'] = args.wn
    if args.zeta is not None:
        p['reference_model.damping'] = args.zeta
    prefix = kind  # node parameters are named <controller>.<gain>
    for opt, name in (('kp', 'kp'), ('kv', 'kv'), ('kd', 'kd'), ('gamma', 'gamma')):
        value = getattr(args, opt)
        if value is None:
            continue
        key = f'{prefix}.{name}'
        if kind == 'lqr' and opt in ('kp', 'kv'):
            continue  # handled below
        if key not in p:
            raise ValueError(f'--{opt} does not apply to the {kind} controller')
        p[key] = value
    if args.theta0 is not None:
        if kind != 'mrac':
            raise ValueError('--theta0 applies to the mrac controller (the combined ones start at 0, 0)')
        p['mrac.theta1_initial'], p['mrac.theta2_initial'] = args.theta0
    ctl = controller_from_parameters(p)
    if kind == 'lqr' and args.kp is not None:
        ctl = controllers.LQRController(
            gains=(args.kp, args.kv if args.kv is not None else 0.0),
            sample_time=args.ts,
            output_limit=ctl.output_limit,
            filter_frequency=ctl.filter_frequency,
            filter_damping=ctl.filter_damping,
        )
    ctl.use_measured_velocity = args.velocity == 'measured'
    return ctl


def cmd_simulate(args):
    ctl = build_controller(args)
    plant = design.plant_model(args.plant)
    res = closed_loop.simulate(
        ctl,
        plant,
        duration=args.duration,
        setpoint=args.setpoint,
        delay=args.delay,
        velocity_feedback=args.velocity == 'measured',
    )
    window = args.window if args.window is not None else args.duration
    metrics = res.metrics(window=window)
    kp, kv = feedback_gains(ctl)
    theta = res.theta[-1] if ctl.kind.endswith('mrac') else (0.0, 0.0)
    # delay-free, unsaturated poles with the final θ: u = −(K_p + θ2) z − K_v ż + …
    K_eff = [kp + theta[1], kv][: plant.nstates]
    poles = design.closed_loop_poles(plant, K_eff)
    if ctl.kind in ('piv', 'l1'):  # controllers with states: the whole linearised loop (HPF velocity)
        from ...analysis.margins import loop_delay_system

        loop = loop_delay_system(ctl, args.plant, 1.0)
        poles = np.linalg.eigvals(loop.A0 + loop.A1)
    result = {
        'controller': ctl.kind,
        'plant': args.plant,
        'K': [float(g) for g in ctl.gains],
        'closed_loop_poles': poles_json(poles),
        'closed_loop_poles_note': 'delay-free, unsaturated; MRAC types with the final θ2',
        **{k: metrics[k] for k in METRIC_KEYS},
        'peak_value': metrics['peak_value'],
        'delay': args.delay,
        'saturation': ctl.output_limit,
        'sample_time': ctl.sample_time,
        'window': window,
        'duration': args.duration,
        'settled': res.is_stable(),
        'oscillation_amplitude': res.oscillation_amplitude(min(5.0, args.duration / 2)),
    }
    if ctl.kind.endswith('mrac'):
        result['theta_final'] = [float(theta[0]), float(theta[1])]
    if args.plot:
        plot_response(
            args.plot,
            res.t,
            res.y,
            res.u,
            res.v,
            args.setpoint,
            f'{ctl.kind} on {args.plant}, Td = {args.delay} s',
            input_label(args.plant),
        )
        result['plot'] = args.plot
    if args.json:
        print(jsonio.dumps((result)))
    else:
        extra = [
            f'delay {args.delay} s, saturation ±{ctl.output_limit}, Ts {ctl.sample_time} s, '
            f'settled: {result["settled"]}'
        ]
        if 'theta_final' in result:
            extra.append(f'θ final = {result["theta_final"]}')
        print_summary(f'{ctl.kind} on {args.plant}', ctl.gains, poles, metrics, extra)
    return 0


def add_parser(sub) -> None:
    """Register ``simulate``."""
    si = sub.add_parser('simulate', help='sampled-data closed loop with delay and saturation')
    si.add_argument('--controller', choices=controllers.CONTROLLER_TYPES, required=True)
    si.add_argument('--kp', type=float)
    si.add_argument('--kv', type=float)
    si.add_argument('--kd', type=float)
    si.add_argument('--gamma', type=float, help='MRAC adaptation gain γ')
    si.add_argument('--theta0', type=parse_float_list, help='mrac: θ1(0),θ2(0)')
    si.add_argument('--wn', type=float, help='reference model ω_n [rad/s]')
    si.add_argument('--zeta', type=float, help='reference model ξ')
    si.add_argument('--wf', type=float, help='HPF ω_f [rad/s]')
    si.add_argument('--xi-f', dest='xi_f', type=float, help='HPF ξ_f')
    si.add_argument('--poles', type=parse_complex_list, help='design K_p, K_v by pole placement')
    si.add_argument('--q', type=parse_float_list, help='design K_p, K_v by LQR with this diag(Q)')
    si.add_argument('--r', type=float, default=1.0)
    si.add_argument('--design-plant', choices=design.PLANTS, help='model for --poles/--q (default --plant)')
    si.add_argument('--delay', type=float, default=0.0, help='actuator transport delay Td [s]')
    si.add_argument(
        '--saturation', type=float, help='output limit (default ±50 rad/s white box, ±1 m/s otherwise; 0 = none)'
    )
    si.add_argument('--ts', type=float, default=controllers.DEFAULT_SAMPLE_TIME, help='controller sample time [s]')
    si.add_argument(
        '--velocity',
        choices=('hpf', 'measured'),
        default='hpf',
        help='velocity feedback: HPF estimate from the altitude, or the plant state',
    )
    si.add_argument('--window', type=float, help='metrics window [s] (default: --duration)')
    add_design_options(si, plant_default='first_order')
    si.set_defaults(func=cmd_simulate, duration=10.0)

"""``altitude_design``: design and simulate the dissertation's altitude controllers.

Subcommands::

    altitude_design pole-placement --poles=-1.5+1.2j,-1.5-1.2j [--plant white_box] [--method acker]
    altitude_design lqr --q 350,50 --r 1            (diagonal of Q)
    altitude_design lqr --mu 50 --form 3.97 --nv 7  (the weight forms (3.94)-(3.97))
    altitude_design simulate --controller pv --kp 2 --kv 0.3 --plant first_order --delay 0.37 --saturation 1
    altitude_design reproduce [--tables 7.3,7.4,7.5,7.6 | all]
    altitude_design payload-study [--full] [--controllers pv,pv_mrac] [--band 0.2] [--json] [--plot f.png]

Every subcommand takes ``--json`` (one JSON object on stdout; keys ``K``, ``closed_loop_poles``
([re, im] pairs), ``overshoot_percent``, ``peak_time``, ``rise_time``, ``settling_time``,
``steady_state_error``, ``control_rms`` and more) and ``--plot FILE.png`` (altitude, control input
and vertical speed, like Figures 7.5–7.8). Metrics: samples every 0.065 s over the window
(default 4.94 s, the dissertation's 5 s runs), 2 % settling time, continuous control RMS.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys

import numpy as np

from . import closed_loop, controllers, design, reproduce
from .metrics import DISSERTATION_WINDOW

METRIC_KEYS = ('overshoot_percent', 'peak_time', 'rise_time', 'settling_time', 'steady_state_error',
               'control_rms')


def parse_complex_list(text: str) -> list[complex]:
    """'-1.5+1.2j,-1.5-1.2j' → [(-1.5+1.2j), (-1.5-1.2j)] (Python complex syntax, 'i' accepted)."""
    try:
        values = [complex(part.strip().replace('i', 'j').replace(' ', '')) for part in text.split(',') if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a comma-separated list of complex numbers: {text!r}') from None
    if not values:
        raise argparse.ArgumentTypeError('at least one pole is required')
    return values


def parse_float_list(text: str) -> list[float]:
    try:
        values = [float(part) for part in text.split(',') if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a comma-separated list of numbers: {text!r}') from None
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'finite numbers required: {text!r}')
    return values


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None  # NaN/inf are not JSON; null means "not defined" (e.g. never settles)
    if isinstance(value, (np.floating, np.integer)):
        return _jsonable(value.item())
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def _poles_json(poles):
    return [[float(np.real(p)), float(np.imag(p))] for p in poles]


def _print_summary(title, K, poles, metrics, extra=()):
    print(title)
    print(f'  K = [{", ".join(f"{k:.4f}" for k in K)}]')
    print('  closed-loop poles: ' + ', '.join(f'{complex(p):.4f}' for p in poles))
    for line in extra:
        print('  ' + line)
    for key in METRIC_KEYS:
        value = metrics[key]
        print(f'  {key:<20} {value:.6g}' if value is not None and math.isfinite(value) else f'  {key:<20} NaN')


def _plot(path, t, y, u, v, setpoint, title, u_label):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(t, y, label='altitude')
    axes[0].plot(t, np.broadcast_to(setpoint, np.shape(t)), '--', label='setpoint')
    axes[0].set_ylabel('z [m]')
    axes[0].legend(loc='lower right')
    axes[0].set_title(title)
    axes[1].plot(t, u)
    axes[1].set_ylabel(u_label)
    axes[2].plot(t, v)
    axes[2].set_ylabel('vertical speed [m/s]')
    axes[2].set_xlabel('t [s]')
    for ax in axes:
        ax.grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _input_label(plant):
    return 'Δω [rad/s]' if plant == 'white_box' else 'vertical-speed command [m/s]'


def _linear_design_output(args, K, title, extra_json):
    plant = design.plant_model(args.plant)
    poles = design.closed_loop_poles(plant, K)
    metrics, t, y, u, v = design.design_step_response(plant, K, duration=args.duration, setpoint=args.setpoint)
    result = {'plant': args.plant, 'K': [float(k) for k in K], 'closed_loop_poles': _poles_json(poles),
              **{k: metrics[k] for k in METRIC_KEYS}, 'peak_value': metrics['peak_value'],
              'window': args.duration, 'sample_time': 0.065, **extra_json}
    if args.plot:
        _plot(args.plot, t, y, u, v, args.setpoint, title, _input_label(args.plant))
        result['plot'] = args.plot
    if args.json:
        print(json.dumps(_jsonable(result)))
    else:
        _print_summary(title, K, poles, metrics)
    return 0


def cmd_pole_placement(args):
    plant = design.plant_model(args.plant)
    K = design.pole_placement_gains(plant, args.poles, args.method)
    return _linear_design_output(args, K, f'pole placement ({args.method}) on {args.plant}: poles {args.poles}',
                                 {'desired_poles': _poles_json(args.poles), 'method': args.method})


def cmd_lqr(args):
    plant = design.plant_model(args.plant)
    if args.q is not None and args.mu is not None:
        raise ValueError('give either --q or --mu, not both')
    if args.q is not None:
        if len(args.q) != plant.nstates:
            raise ValueError(f'--q needs {plant.nstates} diagonal entries for the {args.plant} model')
        Q = np.diag(args.q)
    else:
        Q = design.lqr_weights(args.mu if args.mu is not None else 200.0, args.form, args.nv)
    K, _ = design.lqr_gains(plant, Q, args.r)
    return _linear_design_output(args, K, f'LQR on {args.plant}: Q = diag({np.diag(Q).tolist()}), R = {args.r}',
                                 {'Q': np.diag(Q).tolist(), 'R': args.r})


def build_controller(args):
    """A controller from the ``simulate`` options (defaults: the node's, see node_defaults)."""
    from .node_defaults import DEFAULTS, controller_from_parameters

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
        ctl = controllers.LQRController(gains=(args.kp, args.kv if args.kv is not None else 0.0),
                                        sample_time=args.ts, output_limit=ctl.output_limit,
                                        filter_frequency=ctl.filter_frequency, filter_damping=ctl.filter_damping)
    ctl.use_measured_velocity = args.velocity == 'measured'
    return ctl


def _feedback_gains(ctl):
    """(K_p, K_v) of the fixed-gain part on (z, ż), for the delay-free closed-loop poles."""
    kind = ctl.kind
    if kind == 'p':
        return ctl.kp, 0.0
    if kind in ('pv', 'lqr', 'pv_mrac', 'piv', 'l1'):
        return ctl.kp, ctl.kv
    if kind in ('pd', 'pd_mrac'):
        return ctl.kp, ctl.kd
    return 0.0, 0.0


def cmd_simulate(args):
    ctl = build_controller(args)
    plant = design.plant_model(args.plant)
    res = closed_loop.simulate(ctl, plant, duration=args.duration, setpoint=args.setpoint, delay=args.delay,
                               velocity_feedback=args.velocity == 'measured')
    window = args.window if args.window is not None else args.duration
    metrics = res.metrics(window=window)
    kp, kv = _feedback_gains(ctl)
    theta = res.theta[-1] if ctl.kind.endswith('mrac') else (0.0, 0.0)
    # delay-free, unsaturated poles with the final θ: u = −(K_p + θ2) z − K_v ż + …
    K_eff = [kp + theta[1], kv][:plant.nstates]
    poles = design.closed_loop_poles(plant, K_eff)
    if ctl.kind in ('piv', 'l1'):  # controllers with states: the whole linearised loop (HPF velocity)
        from .analysis.margins import loop_delay_system
        loop = loop_delay_system(ctl, args.plant, 1.0)
        poles = np.linalg.eigvals(loop.A0 + loop.A1)
    result = {'controller': ctl.kind, 'plant': args.plant, 'K': [float(g) for g in ctl.gains],
              'closed_loop_poles': _poles_json(poles),
              'closed_loop_poles_note': 'delay-free, unsaturated; MRAC types with the final θ2',
              **{k: metrics[k] for k in METRIC_KEYS}, 'peak_value': metrics['peak_value'],
              'delay': args.delay, 'saturation': ctl.output_limit, 'sample_time': ctl.sample_time,
              'window': window, 'duration': args.duration, 'settled': res.is_stable(),
              'oscillation_amplitude': res.oscillation_amplitude(min(5.0, args.duration / 2))}
    if ctl.kind.endswith('mrac'):
        result['theta_final'] = [float(theta[0]), float(theta[1])]
    if args.plot:
        _plot(args.plot, res.t, res.y, res.u, res.v, args.setpoint,
              f'{ctl.kind} on {args.plant}, Td = {args.delay} s', _input_label(args.plant))
        result['plot'] = args.plot
    if args.json:
        print(json.dumps(_jsonable(result)))
    else:
        extra = [f'delay {args.delay} s, saturation ±{ctl.output_limit}, Ts {ctl.sample_time} s, '
                 f'settled: {result["settled"]}']
        if 'theta_final' in result:
            extra.append(f'θ final = {result["theta_final"]}')
        _print_summary(f'{ctl.kind} on {args.plant}', ctl.gains, poles, metrics, extra)
    return 0


def cmd_reproduce(args):
    keys = list(reproduce.TABLES) if args.tables == 'all' else [k.strip() for k in args.tables.split(',')]
    unknown = [k for k in keys if k not in reproduce.TABLES]
    if unknown:
        raise ValueError(f'unknown table(s) {unknown}; available: {", ".join(reproduce.TABLES)}')
    tables = {k: reproduce.TABLES[k]() for k in keys}
    first = next(iter(tables.values()))[0]
    if args.plot:
        plant = design.plant_model('white_box')
        _metrics, t, y, u, v = design.design_step_response(plant, first.K) if first.K else (None,) * 5
        if t is not None:
            _plot(args.plot, t, y, u, v, 1.0, f'Table {keys[0]}: {first.label}', _input_label('white_box'))
    if args.json:
        head = first.ours
        out = {'K': list(first.K), 'closed_loop_poles': _poles_json(first.poles),
               **{k: head.get(k, math.nan) for k in METRIC_KEYS},
               'first_row': f'Table {keys[0]} {first.label}',
               'tables': {k: [reproduce.row_to_json(r) for r in rows] for k, rows in tables.items()}}
        if 'rise_time' not in head and first.K:
            out['rise_time'] = design.design_step_response(design.plant_model('white_box'), first.K)[0]['rise_time']
        print(json.dumps(_jsonable(out)))
    else:
        for k, rows in tables.items():
            print(reproduce.format_table(k, rows))
            print()
    return 0


def cmd_payload_study(args):
    from . import payload_study as ps

    kinds = [k.strip() for k in args.controllers.split(',') if k.strip()]
    bad = [k for k in kinds if k not in controllers.CONTROLLER_TYPES]
    if bad or not kinds:
        raise ValueError(f'unknown controller(s) {bad}; expected some of {", ".join(controllers.CONTROLLER_TYPES)}')
    overrides = {}
    if args.gamma is not None:
        for k in kinds:
            if k.endswith('mrac'):
                overrides[k] = {f'{k}.gamma': args.gamma}
    criterion = ps.HoldCriterion(band=args.band, oscillation=args.oscillation, floor=args.floor,
                                 window=args.window if args.window is not None else (10.0 if args.full else 6.0))
    plan = ps.StudyPlan.full() if args.full else ps.StudyPlan()
    if args.masses is not None:
        plan = dataclasses.replace(plan, coarse=tuple(args.masses))
    if args.resolution is not None:
        plan = dataclasses.replace(plan, resolution=args.resolution / 1000.0)
    config = ps.StudyConfig(setpoint=args.setpoint, delay=args.delay, criterion=criterion,
                            setup=ps.CaseSetup() if args.full else ps.CaseSetup.reduced(),
                            overrides=overrides, rotor_speed_max=args.rotor_speed_max,
                            progress=not args.no_progress)
    if any(m < 0 or not math.isfinite(m) for m in plan.coarse) or not plan.coarse:
        raise ValueError('--masses must be non-negative numbers [kg]')
    study = ps.run_study(kinds, config, plan, hanging=not args.no_hanging)
    out = ps.study_json(study)
    # nominal take-off of the first controller without payload (the 0 g instantaneous run before the step)
    disp = study.display['instantaneous']
    metrics = ps.nominal_step_metrics(disp.result, disp.index(kinds[0], 0.0), args.setpoint,
                                      config.setup.payload_time)
    ctl = config.controller(kinds[0])
    kp, kv = _feedback_gains(ctl)
    poles = design.closed_loop_poles(design.plant_model('reduced'), [kp, kv])
    out.update({'K': [float(g) for g in ctl.gains], 'closed_loop_poles': _poles_json(poles),
                **{k: metrics[k] for k in METRIC_KEYS}, 'nominal_run': f'{kinds[0]}, 0 g, take-off before the payload',
                'mode': 'full' if args.full else 'reduced'})
    if args.plot:
        ps.plot_study(study, args.plot)
        out['plot'] = args.plot
    if args.json:
        print(json.dumps(_jsonable(out)))
        return 0
    cfg = study.config
    for line in out['headline']:
        print(line)
    print(f'payload study ({out["mode"]}): quad_sim.batch nonlinear plant, preset {cfg.preset} '
          f'({cfg.params().mass:.3f} kg, w_max {cfg.params().rotor_speed_max:g} rad/s = '
          f'{out["analytic_g"][kinds[0]]["max_thrust_newton"]:.1f} N), Td = {cfg.delay} s, '
          f'command limit ±{cfg.vz_max:g} m/s, setpoint {cfg.setpoint:g} m')
    print(f'criterion: {cfg.criterion.describe(cfg.setpoint)}')
    print(f'search: coarse grid {len(plan.coarse)} masses '
          f'{1000 * min(plan.coarse):.0f}-{1000 * max(plan.coarse):.0f} g, '
          f'refined to <= {1000 * plan.resolution:g} g; {study.runs} runs in {study.runtime:.1f} s')
    for line in ps.limits_table(study):
        print('  ' + line)
    if study.sensitivity:
        s = study.sensitivity
        print(f'sensitivity: rotor limit {s.rotor_speed_max:.1f} rad/s ({s.max_thrust_newton:.2f} N, '
              f'hover limit 135 g):')
        for case in ps.CASES:
            for k, lim in s.limits[case].items():
                print(f'  {case:<14}{k:<10} held {1000 * lim.held:6.1f} g  stable {1000 * lim.stable:6.1f} g '
                      f'({lim.stable_reason or "-"} above)')
    print(f'note: {out["note"]}')
    if args.plot:
        print(f'plot: {args.plot}')
    return 0


def _common(p, plant_default='white_box'):
    p.add_argument('--plant', choices=design.PLANTS, default=plant_default, help='design/simulation model')
    p.add_argument('--duration', type=float, default=DISSERTATION_WINDOW, help='simulated time [s]')
    p.add_argument('--setpoint', type=float, default=1.0, help='step height [m]')
    p.add_argument('--json', action='store_true', help='one JSON object on stdout')
    p.add_argument('--plot', metavar='FILE.png', help='save altitude / control input / vertical speed plot')


def make_parser():
    parser = argparse.ArgumentParser(prog='altitude_design', description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)

    pp = sub.add_parser('pole-placement', help='K by pole placement (2.5)-(2.7)')
    pp.add_argument('--poles', type=parse_complex_list, required=True,
                    help="desired closed-loop poles, e.g. --poles=-1.5+1.2j,-1.5-1.2j")
    pp.add_argument('--method', choices=('acker', 'place'), default='acker')
    _common(pp)
    pp.set_defaults(func=cmd_pole_placement)

    lq = sub.add_parser('lqr', help='K by LQR (2.8)-(2.10)')
    lq.add_argument('--q', type=parse_float_list, help='diagonal of Q, e.g. 350,50')
    lq.add_argument('--mu', type=float, help='weighting constant μ of (3.94)-(3.97)')
    lq.add_argument('--form', choices=('3.94', '3.95', '3.96', '3.97'), default='3.97')
    lq.add_argument('--nv', type=float, default=reproduce.TABLE_7_5_NV, help='n_v of (3.97)')
    lq.add_argument('--r', type=float, default=1.0, help='R (scalar)')
    _common(lq)
    lq.set_defaults(func=cmd_lqr)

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
    si.add_argument('--saturation', type=float,
                    help='output limit (default ±50 rad/s white box, ±1 m/s otherwise; 0 = none)')
    si.add_argument('--ts', type=float, default=controllers.DEFAULT_SAMPLE_TIME, help='controller sample time [s]')
    si.add_argument('--velocity', choices=('hpf', 'measured'), default='hpf',
                    help='velocity feedback: HPF estimate from the altitude, or the plant state')
    si.add_argument('--window', type=float, help='metrics window [s] (default: --duration)')
    _common(si, plant_default='first_order')
    si.set_defaults(func=cmd_simulate, duration=10.0)

    ps = sub.add_parser('payload-study',
                        help='largest payload PV / PV-MRAC hold at 1 m (§5.6.2, §7.7.2), quad_sim.batch')
    ps.add_argument('--controllers', default='pv,pv_mrac', help='comma-separated controller types')
    ps.add_argument('--full', action='store_true',
                    help='the full study (0-1000 g in 25 g, refined to 0.5 g, 40-50 s runs, rotor-limit sensitivity); '
                         'default: the reduced CI form (0-400 g in 100 g, refined to 10 g, 20-24 s runs)')
    ps.add_argument('--masses', type=parse_float_list, help='coarse search grid [kg] (overrides the mode\'s)')
    ps.add_argument('--resolution', type=float, help='refine until the bracket is below this [g]')
    ps.add_argument('--delay', type=float, default=0.37, help='loop (actuator) delay Td [s]')
    ps.add_argument('--gamma', type=float, help='γ of the MRAC controllers (default: the node default)')
    ps.add_argument('--band', type=float, default=0.2, help='hold band around the setpoint [m]')
    ps.add_argument('--oscillation', type=float, default=0.2, help='largest peak-to-peak altitude [m]')
    ps.add_argument('--floor', type=float, default=0.1, help='lowest altitude once airborne [m]')
    ps.add_argument('--window', type=float, default=None, help='evaluation window at the end of each run [s]')
    ps.add_argument('--rotor-speed-max', dest='rotor_speed_max', type=float,
                    help='override the preset rotor limit [rad/s] (thrust-margin sensitivity)')
    ps.add_argument('--no-hanging', dest='no_hanging', action='store_true', help='skip Case 2 (hanging mass)')
    ps.add_argument('--no-progress', dest='no_progress', action='store_true', help='no tqdm bars on stderr')
    ps.add_argument('--setpoint', type=float, default=1.0)
    ps.add_argument('--json', action='store_true')
    ps.add_argument('--plot', metavar='FILE.png', help='altitude responses like Figures 7.41-7.48')
    ps.set_defaults(func=cmd_payload_study)

    rp = sub.add_parser('reproduce', help='recompute Tables 7.3-7.6 (and 7.12, 7.13, 7.15) beside the printed values')
    rp.add_argument('--tables', default='7.3,7.4,7.5,7.6', help="comma-separated table numbers or 'all'")
    rp.add_argument('--json', action='store_true')
    rp.add_argument('--plot', metavar='FILE.png', help='plot the first row of the first table')
    rp.set_defaults(func=cmd_reproduce)
    return parser


def main(argv=None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, 'duration', 1.0) <= 0:
            raise ValueError('--duration must be positive')
        if getattr(args, 'delay', 0.0) < 0:
            raise ValueError('--delay must be >= 0')
        return args.func(args)
    except ValueError as exc:
        print(f'altitude_design: error: {exc}', file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.: stop quietly
        sys.stderr = open(os.devnull, 'w')
        return 0


if __name__ == '__main__':
    sys.exit(main())

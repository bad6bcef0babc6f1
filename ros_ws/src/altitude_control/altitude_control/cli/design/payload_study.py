"""``altitude_design payload-study``: the largest payload each controller holds at 1 m (§5.6.2,
§7.7.2), on quad_sim.batch."""

from __future__ import annotations

import dataclasses
import math

from ... import controllers, design
from ...analysis import jsonio
from ..common import parse_float_list
from .shared import METRIC_KEYS, feedback_gains, poles_json


def cmd_payload_study(args):
    from ... import payload_study as ps

    kinds = [k.strip() for k in args.controllers.split(',') if k.strip()]
    bad = [k for k in kinds if k not in controllers.CONTROLLER_TYPES]
    if bad or not kinds:
        raise ValueError(f'unknown controller(s) {bad}; expected some of {", ".join(controllers.CONTROLLER_TYPES)}')
    overrides = {}
    if args.gamma is not None:
        for k in kinds:
            if k.endswith('mrac'):
                overrides[k] = {f'{k}.gamma': args.gamma}
    criterion = ps.HoldCriterion(
        band=args.band,
        oscillation=args.oscillation,
        floor=args.floor,
        window=args.window if args.window is not None else (10.0 if args.full else 6.0),
    )
    plan = ps.StudyPlan.full() if args.full else ps.StudyPlan()
    if args.masses is not None:
        plan = dataclasses.replace(plan, coarse=tuple(args.masses))
    if args.resolution is not None:
        plan = dataclasses.replace(plan, resolution=args.resolution / 1000.0)
    config = ps.StudyConfig(
        setpoint=args.setpoint,
        delay=args.delay,
        criterion=criterion,
        setup=ps.CaseSetup() if args.full else ps.CaseSetup.reduced(),
        overrides=overrides,
        rotor_speed_max=args.rotor_speed_max,
        progress=not args.no_progress,
    )
    if any(m < 0 or not math.isfinite(m) for m in plan.coarse) or not plan.coarse:
        raise ValueError('--masses must be non-negative numbers [kg]')
    study = ps.run_study(kinds, config, plan, hanging=not args.no_hanging)
    out = ps.study_json(study)
    # nominal take-off of the first controller without payload (the 0 g instantaneous run before the step)
    disp = study.display['instantaneous']
    metrics = ps.nominal_step_metrics(disp.result, disp.index(kinds[0], 0.0), args.setpoint, config.setup.payload_time)
    ctl = config.controller(kinds[0])
    kp, kv = feedback_gains(ctl)
    poles = design.closed_loop_poles(design.plant_model('reduced'), [kp, kv])
    out.update(
        {
            'K': [float(g) for g in ctl.gains],
            'closed_loop_poles': poles_json(poles),
            **{k: metrics[k] for k in METRIC_KEYS},
            'nominal_run': f'{kinds[0]}, 0 g, take-off before the payload',
            'mode': 'full' if args.full else 'reduced',
        }
    )
    if args.plot:
        ps.plot_study(study, args.plot)
        out['plot'] = args.plot
    if args.json:
        print(jsonio.dumps((out)))
        return 0
    cfg = study.config
    for line in out['headline']:
        print(line)
    print(
        f'payload study ({out["mode"]}): quad_sim.batch nonlinear plant, preset {cfg.preset} '
        f'({cfg.params().mass:.3f} kg, w_max {cfg.params().rotor_speed_max:g} rad/s = '
        f'{out["analytic_g"][kinds[0]]["max_thrust_newton"]:.1f} N), Td = {cfg.delay} s, '
        f'command limit ±{cfg.vz_max:g} m/s, setpoint {cfg.setpoint:g} m'
    )
    print(f'criterion: {cfg.criterion.describe(cfg.setpoint)}')
    print(
        f'search: coarse grid {len(plan.coarse)} masses '
        f'{1000 * min(plan.coarse):.0f}-{1000 * max(plan.coarse):.0f} g, '
        f'refined to <= {1000 * plan.resolution:g} g; {study.runs} runs in {study.runtime:.1f} s'
    )
    for line in ps.limits_table(study):
        print('  ' + line)
    if study.sensitivity:
        s = study.sensitivity
        print(
            f'sensitivity: rotor limit {s.rotor_speed_max:.1f} rad/s ({s.max_thrust_newton:.2f} N, hover limit 135 g):'
        )
        for case in ps.CASES:
            for k, lim in s.limits[case].items():
                print(
                    f'  {case:<14}{k:<10} held {1000 * lim.held:6.1f} g  stable {1000 * lim.stable:6.1f} g '
                    f'({lim.stable_reason or "-"} above)'
                )
    print(f'note: {out["note"]}')
    if args.plot:
        print(f'plot: {args.plot}')
    return 0


def add_parser(sub) -> None:
    """Register ``payload-study``."""
    ps = sub.add_parser(
        'payload-study', help='largest payload PV / PV-MRAC hold at 1 m (§5.6.2, §7.7.2), quad_sim.batch'
    )
    ps.add_argument('--controllers', default='pv,pv_mrac', help='comma-separated controller types')
    ps.add_argument(
        '--full',
        action='store_true',
        help='the full study (0-1000 g in 25 g, refined to 0.5 g, 40-50 s runs, rotor-limit sensitivity); '
        'default: the reduced CI form (0-400 g in 100 g, refined to 10 g, 20-24 s runs)',
    )
    ps.add_argument('--masses', type=parse_float_list, help='coarse search grid [kg] (overrides the mode\'s)')
    ps.add_argument('--resolution', type=float, help='refine until the bracket is below this [g]')
    ps.add_argument('--delay', type=float, default=0.37, help='loop (actuator) delay Td [s]')
    ps.add_argument('--gamma', type=float, help='γ of the MRAC controllers (default: the node default)')
    ps.add_argument('--band', type=float, default=0.2, help='hold band around the setpoint [m]')
    ps.add_argument('--oscillation', type=float, default=0.2, help='largest peak-to-peak altitude [m]')
    ps.add_argument('--floor', type=float, default=0.1, help='lowest altitude once airborne [m]')
    ps.add_argument('--window', type=float, default=None, help='evaluation window at the end of each run [s]')
    ps.add_argument(
        '--rotor-speed-max',
        dest='rotor_speed_max',
        type=float,
        help='override the preset rotor limit [rad/s] (thrust-margin sensitivity)',
    )
    ps.add_argument('--no-hanging', dest='no_hanging', action='store_true', help='skip Case 2 (hanging mass)')
    ps.add_argument('--no-progress', dest='no_progress', action='store_true', help='no tqdm bars on stderr')
    ps.add_argument('--setpoint', type=float, default=1.0)
    ps.add_argument('--json', action='store_true')
    ps.add_argument('--plot', metavar='FILE.png', help='altitude responses like Figures 7.41-7.48')
    ps.set_defaults(func=cmd_payload_study)

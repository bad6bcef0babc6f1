"""``altitude_analyze robustness``: options, the run, the summary (see the package docstring).

    altitude_analyze robustness --controller p --plant first_order --sampling continuous --saturation 0 \\
        --vary delay=0.2:1.0 --vary kp=0.5:8 --samples 400 --seed 1 --out p.parquet --plot p.png --json
    altitude_analyze robustness --controller pv_mrac --plant reduced --vary delay=0:1 --vary plant_gain=0.3:3 \\
        --grid 30 --scheduler tcp://10.0.0.5:8786 --out pvmrac.parquet
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
from robot_common.keywords import dataclass_from, keywords_from

from .. import controllers
from . import boundaries
from .study import DESIGNS, PLANTS, SAMPLINGS, StudySpec, parse_axis, parse_spec_text

#: simulate-style gain options, each setting the node parameter ``<controller>.<option>``
GAIN_OPTIONS = ('kp', 'kv', 'kd', 'ki', 'gamma')
#: plant values fixed by an option when not varied (StudySpec.nominal keys, options with dashes)
NOMINAL_OPTIONS = ('delay', 'plant_gain', 'time_constant', 'payload', 'noise_std')
#: reference model and HPF options → (node parameter, help)
FILTER_OPTIONS = {
    'wn': ('reference_model.natural_frequency', 'reference model ω_n [rad/s]'),
    'zeta': ('reference_model.damping', 'reference model ξ'),
    'wf': ('filter.natural_frequency', 'HPF ω_f [rad/s]'),
    'xi_f': ('filter.damping', 'HPF ξ_f'),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The subcommand's options (registered by analyze_cli)."""
    p.add_argument('--controller', choices=controllers.CONTROLLER_TYPES, required=True)
    for opt in GAIN_OPTIONS:
        p.add_argument(f'--{opt}', type=float, help=f'fixed {opt} (default: the node default)')
    p.add_argument('--theta0', help='mrac: θ1(0),θ2(0)')
    for opt, (_parameter, text) in FILTER_OPTIONS.items():
        p.add_argument(f'--{opt.replace("_", "-")}', type=float, help=text)
    p.add_argument('--ts', type=float, default=controllers.DEFAULT_SAMPLE_TIME, help='controller sample time [s]')
    p.add_argument('--plant', choices=tuple(PLANTS), default='reduced')
    p.add_argument(
        '--vary',
        action='append',
        default=[],
        metavar='NAME=LO:HI',
        help='varied axis (repeatable): delay, plant_gain, time_constant, payload, noise_std, ki, kp, kv, kd, gamma',
    )
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument('--grid', type=int, help='N points per varied axis')
    how.add_argument('--samples', type=int, help='N Monte-Carlo samples')
    p.add_argument('--sampling-design', choices=DESIGNS, default='lhs', help='Latin hypercube or uniform')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument(
        '--sampling',
        choices=SAMPLINGS,
        default='sampled',
        help='controller sampled every --ts, or continuous (every integration step)',
    )
    p.add_argument('--step', type=float, help='integration step [s] (default 1 ms continuous, T_s/13 sampled)')
    p.add_argument('--saturation', type=float, default=1.0, help='±command limit, 0 = none')
    p.add_argument('--duration', type=float, default=20.0, help='simulated time per sample [s]')
    p.add_argument('--setpoint', type=float, default=1.0, help='step height [m]')
    p.add_argument('--spec', default='overshoot=5,settling=4', help='overshoot=PERCENT,settling=SECONDS')
    for name in NOMINAL_OPTIONS:
        option = name.replace('_', '-')
        p.add_argument(f'--{option}', type=float, default=None, help=f'nominal {option} when not varied')
    p.add_argument('--out', metavar='FILE.parquet|FILE.csv', help="every sample's record, written as tasks finish")
    p.add_argument('--resume', action='store_true', help='complete the partial --out of the same command')
    p.add_argument('--scheduler', metavar='tcp://HOST:PORT', help='an existing Dask cluster (default: local)')
    p.add_argument('--workers', type=int, help='local worker processes (default: one per core)')
    p.add_argument('--task-size', type=int, help='samples per task (default: from the study)')
    p.add_argument('--json', action='store_true', help='print one summary object')
    p.add_argument('--plot', metavar='FILE.png', help='map over the first two varied axes')


def spec_from_args(args) -> StudySpec:
    """The StudySpec the options describe (ValueError on bad input)."""
    from ..node_defaults import PARAMETERS

    kind = args.controller
    parameters = {}
    for opt in GAIN_OPTIONS:
        value = getattr(args, opt)
        if value is not None:
            key = f'{kind}.{opt}'
            if key not in PARAMETERS:
                raise ValueError(f'--{opt} does not apply to the {kind} controller')
            parameters[key] = value
    for opt, (key, _text) in FILTER_OPTIONS.items():
        if getattr(args, opt) is not None:
            parameters[key] = getattr(args, opt)
    if args.theta0 is not None:
        if 'mrac.theta1_initial' not in PARAMETERS or kind != 'mrac':
            raise ValueError('--theta0 applies to the mrac controller')
        try:
            t1, t2 = (float(v) for v in args.theta0.split(','))
        except ValueError:
            raise ValueError('--theta0 expects θ1,θ2') from None
        parameters['mrac.theta1_initial'], parameters['mrac.theta2_initial'] = t1, t2
    nominal = {k: v for k, v in keywords_from(args, *NOMINAL_OPTIONS).items() if v is not None}
    spec_limits = parse_spec_text(args.spec)
    # the options named as StudySpec's fields (plant, grid, samples, seed, sampling, step,
    # saturation, duration, setpoint, task_size) pass on as they are
    return dataclass_from(
        StudySpec,
        args,
        controller=kind,
        axes=[parse_axis(v) for v in args.vary],
        design=args.sampling_design,
        sample_time=args.ts,
        spec_overshoot=spec_limits.get('overshoot', 5.0),
        spec_settling=spec_limits.get('settling', 4.0),
        nominal=nominal,
        parameters=parameters,
    )


def analytic_summary(spec: StudySpec, table) -> dict | None:
    """How the samples' classification compares with the analytic boundary of the loop."""
    values = {a.name: np.asarray(table.column(a.name).to_numpy(), float) for a in spec.axes}
    stable = np.asarray(table.column('stable').to_pylist(), bool)
    if boundaries.is_first_order_p(spec):
        margin = boundaries.p_loop_margin(spec, values)
        outside = np.abs(margin - 1.0) > 0.02
        agree = stable[outside] == (margin[outside] < 1.0)
        return {
            'boundary': boundaries.boundary_text(spec),
            'band': '±2 % of the critical gain',
            'samples_outside_band': int(outside.sum()),
            'agreement_outside_band': float(agree.mean()) if outside.any() else math.nan,
            'disagreeing_samples': [int(s) for s in np.asarray(table.column('sample').to_pylist())[outside][~agree]][
                :20
            ],
        }
    if boundaries.dde_system(spec, {}) is not None:
        # at most 2000 samples, evenly spaced (a root computation each)
        pick = np.unique(np.linspace(0, len(stable) - 1, min(len(stable), 2000)).astype(int))
        values = {k: v[pick] for k, v in values.items()}
        stable = stable[pick]
        predicted = boundaries.dde_predicted_stable(spec, values)
        return {
            'boundary': boundaries.boundary_text(spec),
            'checked_samples': int(len(pick)),
            'dde_stable': int(predicted.sum()),
            'agreement_with_dde': float((predicted == stable).mean()),
            'empirically_stable_where_dde_unstable': int((stable & ~predicted).sum()),
            'empirically_unstable_where_dde_stable': int((~stable & predicted).sum()),
        }
    return None


def run(args) -> dict:
    """Run the study the options describe; returns the summary object."""
    from . import engine, plotting, results
    from .evaluate import criterion_text
    from .study_store import open_store

    spec = spec_from_args(args)
    if args.resume and not args.out:
        raise ValueError('--resume needs --out (the partial file to complete)')
    if args.workers is not None and args.workers < 1:
        raise ValueError('--workers must be positive')
    store: Any = open_store(spec, args.out, args.resume)
    figures = engine.run_study(spec, store, scheduler=args.scheduler, workers=args.workers)
    table = results.read_records(args.out) if args.out else store.table()
    summary = {
        'controller': spec.controller,
        'plant': spec.plant,
        'sampling': spec.sampling,
        'axes': [[a.name, a.low, a.high] for a in spec.axes],
        'seed': spec.seed,
        **plotting.region_fractions(table),
        'criterion': criterion_text(spec),
        **figures,
        'fingerprint': spec.fingerprint(),
    }
    summary['analytic'] = analytic_summary(spec, table)
    values = {a.name: np.asarray(table.column(a.name).to_numpy(), float) for a in spec.axes}
    summary['stability_radius'] = boundaries.radius_check(spec, values, table.column('stable').to_pylist())
    if args.out:
        summary['out'] = args.out
    if args.plot:
        summary.update(plotting.plot_map(spec, table, args.plot))
    return summary


def text_lines(summary: dict) -> list[str]:
    lines = [
        f'{summary["controller"]} on {summary["plant"]} ({summary["sampling"]}): {summary["samples"]} samples, '
        f'{summary["stable_fraction"] * 100:.2f} % stable, {summary["spec_fraction"] * 100:.2f} % meet the spec',
        f'{summary["tasks"]} tasks ({summary["tasks_computed"]} computed, {summary["tasks_resumed"]} resumed) on '
        f'{summary["workers"]} workers: {summary["samples_per_s"]:.1f} samples/s',
        summary['criterion'],
    ]
    a = summary.get('analytic')
    if a and 'agreement_outside_band' in a:
        lines.append(
            f'{a["boundary"]}: {100 * a["agreement_outside_band"]:.2f} % of the {a["samples_outside_band"]} '
            f'samples outside {a["band"]} classified as the bound says'
        )
    elif a:
        lines.append(f'{a["boundary"]}: agreement {100 * a["agreement_with_dde"]:.2f} %')
    r = summary.get('stability_radius')
    if r:
        lines.append(
            f'stability radius {r["radius"]:.4g}: {r["stable_inside"]}/{r["samples_inside"]} samples inside '
            f'the ball are stable'
        )
    return lines

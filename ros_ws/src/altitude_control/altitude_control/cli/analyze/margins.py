"""``altitude_analyze margins``: delay and gain margins of the altitude controllers.

    altitude_analyze margins [--controllers pv,pv_mrac,piv,l1] [--plants reduced,black_box]
                             [--td 0.37] [-p l1.bandwidth=1.0 ...] [--confirm] [--json]

For each controller (built from the node's parameters, :mod:`altitude_control.node_defaults`,
overridden by ``-p``) and each model: the delay margin from the DDE roots
(:mod:`altitude_control.analysis.margins`) and the K_g interval that stays stable at ``--td``.
``--confirm`` also simulates the sampled loop (1 mm step, no saturation) at 0.9 and 1.1 times
the delay margin and prints the amplitude ratio of the last 10 s to the 10 s before (< 1 decays,
> 1 grows).
"""

from __future__ import annotations

import argparse
import math

from ... import controllers
from ...analysis import jsonio, margins
from ...node_defaults import DEFAULTS, PARAMETERS, controller_from_parameters

DEFAULT_CONTROLLERS = ('pv', 'pv_mrac', 'piv', 'l1')


def _names(text: str, allowed, what: str) -> list[str]:
    names = [n.strip() for n in text.split(',') if n.strip()]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise argparse.ArgumentTypeError(f'unknown {what} {bad or text!r}; expected some of {", ".join(allowed)}')
    return names


def _override(text: str) -> tuple[str, float | str]:
    name, sep, value = text.partition('=')
    if not sep or name not in PARAMETERS or name == 'controller':
        raise argparse.ArgumentTypeError(f'-p expects NAME=VALUE with a node parameter name, got {text!r}')
    kind = type(DEFAULTS[name])
    try:
        return name, (value if kind is str else float(value))
    except ValueError:
        raise argparse.ArgumentTypeError(f'-p {name}: not a number: {value!r}') from None


def add_parser(sub, common) -> None:
    """Register the ``margins`` subcommand on the subparsers ``sub``."""
    m = sub.add_parser('margins', help='delay margin (DDE roots) and gain margin over K_g of each controller')
    m.add_argument(
        '--controllers',
        type=lambda t: _names(t, controllers.CONTROLLER_TYPES, 'controller'),
        default=list(DEFAULT_CONTROLLERS),
        help='comma-separated (default pv,pv_mrac,piv,l1)',
    )
    m.add_argument(
        '--plants',
        type=lambda t: _names(t, margins.MARGIN_PLANTS, 'plant'),
        default=list(margins.MARGIN_PLANTS),
        help='comma-separated: reduced, black_box',
    )
    m.add_argument('--td', type=float, default=0.37, help='actuator delay of the gain margins [s]')
    m.add_argument(
        '-p',
        dest='overrides',
        action='append',
        type=_override,
        default=[],
        metavar='NAME=VALUE',
        help='override a node parameter (e.g. l1.bandwidth=1.5); repeatable',
    )
    m.add_argument('--confirm', action='store_true', help='simulate at 0.9 and 1.1 times each delay margin')
    common(m, plot=False)
    m.set_defaults(func=run)


def _fmt(x: float, digits: int = 3) -> str:
    if math.isinf(x):
        return '∞'
    return 'nan' if math.isnan(x) else f'{x:.{digits}f}'


def run(args) -> None:
    """Print the margins table (or one JSON object with ``--json``)."""
    if not (math.isfinite(args.td) and args.td >= 0):
        raise ValueError(f'--td must be a finite delay >= 0, got {args.td}')
    rows, lines = (
        [],
        [
            f'{"controller":>10} {"plant":>10} {"delay margin Td [s]":>20} {"ω [rad/s]":>10} '
            f'{"K_g factor stable at Td=" + format(args.td, "g"):>28}' + ('  sim 0.9/1.1' if args.confirm else '')
        ],
    )
    for kind in args.controllers:
        params = dict(DEFAULTS, controller=kind, **dict(args.overrides))
        ctl = controller_from_parameters(params)
        for plant in args.plants:
            m = margins.controller_margins(ctl, plant, loop_delay=args.td)
            row = jsonio.to_jsonable(m)
            row['gains'] = ctl.gains
            text = (
                f'{kind:>10} {plant:>10} {_fmt(m.delay_margin):>20} {_fmt(m.crossing_frequency, 2):>10} '
                f'{"[" + _fmt(m.gain_margin_low) + ", " + _fmt(m.gain_margin_high) + "]":>28}'
            )
            if args.confirm and math.isfinite(m.delay_margin) and m.delay_margin > 0:
                below, above = margins.confirm_delay_margin(params, plant, m.delay_margin)
                row['simulated_growth'] = {'below': below, 'above': above}
                text += f'  {below:.3g} / {above:.3g}'
            rows.append(row)
            lines.append(text)
    lines.append(
        'delay margin: largest actuator delay with every DDE root in the LHP (ZOH counted as '
        'T_s/2); K_g factor: plant gain range around nominal that stays stable.'
    )
    if args.json:
        print(jsonio.dumps({'td': args.td, 'margins': rows}))
    else:
        print('\n'.join(lines))

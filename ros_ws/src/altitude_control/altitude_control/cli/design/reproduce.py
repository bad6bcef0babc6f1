"""``altitude_design reproduce``: Tables 7.3-7.6 (and 7.7, 7.12, 7.13, 7.15) recomputed beside the printed values."""

from __future__ import annotations

import math

from ... import design, reproduce
from ...analysis import jsonio
from .shared import METRIC_KEYS, input_label, plot_response, poles_json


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
            plot_response(args.plot, t, y, u, v, 1.0, f'Table {keys[0]}: {first.label}', input_label('white_box'))
    if args.json:
        head = first.ours
        out = {
            'K': list(first.K),
            'closed_loop_poles': poles_json(first.poles),
            **{k: head.get(k, math.nan) for k in METRIC_KEYS},
            'first_row': f'Table {keys[0]} {first.label}',
            'tables': {k: [reproduce.row_to_json(r) for r in rows] for k, rows in tables.items()},
        }
        if 'rise_time' not in head and first.K:
            out['rise_time'] = design.design_step_response(design.plant_model('white_box'), first.K)[0]['rise_time']
        print(jsonio.dumps((out)))
    else:
        for k, rows in tables.items():
            print(reproduce.format_table(k, rows))
            print()
    return 0


def add_parser(sub) -> None:
    """Register ``reproduce``."""
    rp = sub.add_parser('reproduce', help='recompute Tables 7.3-7.6 (and 7.12, 7.13, 7.15) beside the printed values')
    rp.add_argument('--tables', default='7.3,7.4,7.5,7.6', help="comma-separated table numbers or 'all'")
    rp.add_argument('--json', action='store_true')
    rp.add_argument('--plot', metavar='FILE.png', help='plot the first row of the first table')
    rp.set_defaults(func=cmd_reproduce)

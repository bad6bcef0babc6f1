"""``altitude_design pole-placement``: K by pole placement (2.5)-(2.7)."""

from __future__ import annotations

from ... import design
from ..common import parse_complex_list
from .shared import add_design_options, linear_design_output, poles_json


def cmd_pole_placement(args):
    plant = design.plant_model(args.plant)
    K = design.pole_placement_gains(plant, args.poles, args.method)
    return linear_design_output(
        args,
        K,
        f'pole placement ({args.method}) on {args.plant}: poles {args.poles}',
        {'desired_poles': poles_json(args.poles), 'method': args.method},
    )


def add_parser(sub) -> None:
    """Register ``pole-placement``."""
    pp = sub.add_parser('pole-placement', help='K by pole placement (2.5)-(2.7)')
    pp.add_argument(
        '--poles',
        type=parse_complex_list,
        required=True,
        help="desired closed-loop poles, e.g. --poles=-1.5+1.2j,-1.5-1.2j",
    )
    pp.add_argument('--method', choices=('acker', 'place'), default='acker')
    add_design_options(pp)
    pp.set_defaults(func=cmd_pole_placement)

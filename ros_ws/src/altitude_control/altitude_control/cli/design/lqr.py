"""``altitude_design lqr``: K by LQR (2.8)-(2.10), Q from its diagonal or the weight forms (3.94)-(3.97)."""

from __future__ import annotations

import numpy as np

from ... import design, reproduce
from ..common import parse_float_list
from .shared import add_design_options, linear_design_output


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
    return linear_design_output(
        args,
        K,
        f'LQR on {args.plant}: Q = diag({np.diag(Q).tolist()}), R = {args.r}',
        {'Q': np.diag(Q).tolist(), 'R': args.r},
    )


def add_parser(sub) -> None:
    """Register ``lqr``."""
    lq = sub.add_parser('lqr', help='K by LQR (2.8)-(2.10)')
    lq.add_argument('--q', type=parse_float_list, help='diagonal of Q, e.g. 350,50')
    lq.add_argument('--mu', type=float, help='weighting constant μ of (3.94)-(3.97)')
    lq.add_argument('--form', choices=('3.94', '3.95', '3.96', '3.97'), default='3.97')
    lq.add_argument('--nv', type=float, default=reproduce.TABLE_7_5_NV, help='n_v of (3.97)')
    lq.add_argument('--r', type=float, default=1.0, help='R (scalar)')
    add_design_options(lq)
    lq.set_defaults(func=cmd_lqr)

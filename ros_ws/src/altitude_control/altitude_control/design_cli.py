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
import os
import sys

from .cli.design import lqr, payload_study, pole_placement, reproduce, simulate

#: The subcommands, in ``--help`` order: one module each under :mod:`altitude_control.cli.design`.
VERBS = (pole_placement, lqr, simulate, payload_study, reproduce)


def make_parser() -> argparse.ArgumentParser:
    """The ``altitude_design`` parser with every subcommand of :data:`VERBS`."""
    parser = argparse.ArgumentParser(prog='altitude_design', description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    for verb in VERBS:
        verb.add_parser(sub)
    return parser


def main(argv=None) -> int:
    """Run ``altitude_design``; returns the exit code (0, or 2 with one error line)."""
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

"""altitude_analyze: delay estimation, DDE roots, real stability radius, system identification.

    altitude_analyze delay lambert --overshoot 2.3 --peak-time 3.055 --kp 1.31 [--json] [--plot F.png]
    altitude_analyze delay lambert --real-root -2.0 --kp 1.31
    altitude_analyze delay experimental --overshoot 2.3 --peak-time 3.055 --kp 1.31 [--json]
    altitude_analyze delay fit BAG [--kp 1.31] [--fixed-gain] [--json] [--plot F.png]
    altitude_analyze roots --kp 2 --kv 0.3 --td 0.37 [--json] [--plot F.png]
    altitude_analyze roots --model second-order --kp 1.31 --kg 0.9451 --tau 0.1304 --td 0.37
    altitude_analyze roots --A0 '[[0,1],[0,-7.67]]' --A1 '[[0,0],[-9.49,0]]' [--C ...] --td 0.37
    altitude_analyze stability-radius --preset first-order|second-order --perturb A|B|AB [--json]
    altitude_analyze stability-radius --A '[[..]]' --B '[[..]]' --E .. --FA .. --FB .. --td 0.37
    altitude_analyze sysid BAG... [--dt 0.065] [--json]
    altitude_analyze report --out-dir DIR [--markdown FILE] [--json]
    altitude_analyze robustness --controller pv --plant reduced --vary delay=0:1 --vary plant_gain=0.3:3 --grid 30
        [--samples N --seed S] [--out F.parquet|F.csv [--resume]] [--scheduler tcp://H:P] [--json] [--plot F.png]

Every subcommand with --json prints one JSON object (complex numbers as [re, im]).
"""

from __future__ import annotations

import argparse
import sys

from .cli.analyze import delay, margins, report, robustness, roots, stability_radius, sysid
from .cli.common import add_output_options, run_main

#: The subcommands, in ``--help`` order: one module each under :mod:`altitude_control.cli.analyze`.
VERBS = (delay, roots, stability_radius, sysid, report, robustness, margins)


def build_parser() -> argparse.ArgumentParser:
    """The ``altitude_analyze`` parser with every subcommand of :data:`VERBS`."""
    p = argparse.ArgumentParser(
        prog='altitude_analyze', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest='command', required=True)
    for verb in VERBS:
        if verb is margins:
            verb.add_parser(sub, add_output_options)
        else:
            verb.add_parser(sub)
    return p


def main(argv=None) -> int:
    """Run ``altitude_analyze``; returns the exit code (0, or 2 with one error line)."""
    return run_main(build_parser(), 'altitude_analyze', argv)


if __name__ == '__main__':
    sys.exit(main())

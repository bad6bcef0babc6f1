"""``ros2 bag record|play|info ...``: the mcap_bag executables (``./run mcap_bag VERB ...``), which
take ros2 bag's Jazzy options."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
VERBS = ('record', 'play', 'info')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('verb', choices=VERBS, help='record, play or info (each has its own --help)')
    parser.add_argument('argv', nargs=argparse.REMAINDER, help='arguments of the verb')


def main(args) -> int:
    return delegate(argparse.Namespace(rest=[args.verb, *args.argv]))


def delegate(args) -> int:
    """Replace this process with ``./run mcap_bag VERB ...``; exit 2 for a missing/unknown verb."""
    if not args.rest or args.rest[0] not in VERBS:
        given = f" '{args.rest[0]}'" if args.rest else ''
        sys.stderr.write(
            f"ros2 bag: error: unknown or missing verb{given}: choose from {', '.join(VERBS)} (see ros2 bag --help)\n"
        )
        return 2
    os.execv(str(ROOT / 'run'), [str(ROOT / 'run'), 'mcap_bag', *args.rest])
    return 1

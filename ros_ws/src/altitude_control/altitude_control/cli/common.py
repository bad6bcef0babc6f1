"""What every subcommand of the altitude tools shares: option groups, validators, output."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Callable, Sequence

import numpy as np

from ..analysis import jsonio


def json_matrix(text: str) -> np.ndarray:
    """A matrix given as JSON (``'[[0,1],[0,-7.67]]'``); raises ArgumentTypeError with the reason."""
    try:
        m = np.atleast_2d(np.asarray(json.loads(text), dtype=float))
    except (ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(f'not a JSON matrix: {text!r} ({exc})') from exc
    return m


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
    """'1,2.5' → [1.0, 2.5]; raises ArgumentTypeError for an empty list or a non-finite number."""
    try:
        values = [float(part) for part in text.split(',') if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a comma-separated list of numbers: {text!r}') from None
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'finite numbers required: {text!r}')
    return values


def add_output_options(sp: argparse.ArgumentParser, plot: bool = True) -> None:
    """``--json`` (one JSON object on stdout) and, with ``plot``, ``--plot FILE.png``."""
    sp.add_argument('--json', action='store_true', help='print one JSON object')
    if plot:
        sp.add_argument('--plot', metavar='FILE.png', help='write a figure')


def emit(args: argparse.Namespace, obj: Any, text_lines: Sequence[str]) -> None:
    """Print ``obj`` as one JSON line (``--json``, :mod:`jsonio`) or the text lines."""
    if args.json:
        print(jsonio.dumps(obj))
    else:
        print('\n'.join(text_lines))


def run_main(
    parser: argparse.ArgumentParser,
    prog: str,
    argv: Sequence[str] | None,
    errors: tuple = (ValueError, FileNotFoundError, RuntimeError),
) -> int:
    """Parse ``argv`` and run the chosen subcommand (``args.func``); returns the exit code: 0, or 2
    with one line ``<prog>: error: ...`` on stderr (and ``{"error": ...}`` with ``--json``) for one
    of ``errors``. Usage errors exit 2 through argparse."""
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], Any] = args.func
    try:
        func(args)
    except errors as exc:
        if getattr(args, 'json', False):
            print(json.dumps({'error': str(exc)}))
        print(f'{prog}: error: {exc}', file=sys.stderr)
        return 2
    return 0

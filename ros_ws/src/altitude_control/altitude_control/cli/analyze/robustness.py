"""``altitude_analyze robustness``: stability / specification maps on Dask (:mod:`altitude_control.robustness`)."""

from __future__ import annotations

from ...analysis import jsonio
from ..common import emit


def cmd_robustness(args):
    from ...robustness import cli as robustness_cli

    summary = robustness_cli.run(args)
    emit(args, jsonio.to_jsonable(summary), robustness_cli.text_lines(summary))


def add_parser(sub) -> None:
    """Register ``robustness``."""
    from ...robustness import cli as robustness_cli

    rob = sub.add_parser('robustness', help='stability / specification maps over delay and model uncertainty (Dask)')
    robustness_cli.add_arguments(rob)
    rob.set_defaults(func=cmd_robustness)

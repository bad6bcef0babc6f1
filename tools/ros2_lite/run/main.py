"""``ros2 run PKG EXE [args...]``: hands over to the repository's ./run (the installed executable
in the workspace environment)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('package_name', help='name of the ROS package')
    parser.add_argument('executable_name', help='name of the executable')
    parser.add_argument('argv', nargs=argparse.REMAINDER, help='arguments of the executable (--ros-args ...)')


def main(args) -> int:
    return delegate(argparse.Namespace(rest=[args.package_name, args.executable_name, *args.argv]))


def delegate(args) -> int:
    """Replace this process with ./run; returns only if exec fails."""
    os.execv(str(ROOT / 'run'), [str(ROOT / 'run'), *args.rest])
    return 1

"""Command line of ``./launch``, shaped like ``ros2 launch``:

./launch [-s] <package> <file> [name:=value ...]
./launch [-s] <path/to/file.launch.yaml> [name:=value ...]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from . import runner, substitutions
from .document import LaunchError
from .interpreter import Interpreter, declared_args, find_prefix


def locate(package_or_file: str, file_name: str | None) -> Path:
    """The launch file: an existing path, or the one file of that name under share/<package>/
    (searched recursively, as ros2 launch does); raises LaunchError."""
    if file_name is None:
        path = Path(package_or_file)
        if not path.is_file():
            raise LaunchError(None, None, f"'{package_or_file}' is not a file (usage: ./launch <package> <file> ...)")
        return path
    try:
        share = find_prefix(package_or_file) / 'share' / package_or_file
    except ValueError as exc:
        raise LaunchError(None, None, str(exc)) from None
    matches = sorted(p for p in share.rglob(file_name) if p.is_file())
    if not matches:
        known = sorted(p.name for p in share.rglob('*launch.*') if p.is_file())
        raise LaunchError(
            None,
            None,
            f"file '{file_name}' was not found in the share directory of package "
            f"'{package_or_file}' (launch files: {', '.join(known) or 'none'})",
        )
    if len(matches) > 1:
        raise LaunchError(
            None,
            None,
            f"file '{file_name}' matches several files in package '{package_or_file}': "
            + ', '.join(str(m) for m in matches),
        )
    return matches[0]


def parse_arguments(items: list[str]) -> dict[str, str]:
    """``name:=value`` pairs (the last of duplicates wins); raises LaunchError."""
    out = {}
    for item in items:
        name, sep, value = item.partition(':=')
        if not sep or not name:
            raise LaunchError(None, None, f"malformed launch argument '{item}', expected '<name>:=<value>'")
        out[name] = value
    return out


def show_args(path: Path) -> str:
    """The file's arguments in the layout of ``ros2 launch -s`` (ros2launch ``api.py``)."""
    args = declared_args(path)
    out = ["Arguments (pass arguments as '<name>:=<value>'):"]
    for arg in args:
        description = arg.description or 'no description given'
        if arg.choices:
            description += f' Valid choices are: {arg.choices}'
        msg = f"\n    '{arg.name}':\n        {description}"
        if arg.default is not None:
            msg += f'\n        (default: {substitutions.describe(arg.default)})'
        out.append(msg)
    if not args:
        out.append('\n  No arguments.')
    return '\n'.join(out) + '\n'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='./launch', description='Run a ROS 2 YAML launch file (the subset of the format this project uses).'
    )
    parser.add_argument(
        '-s',
        '--show-args',
        '--show-arguments',
        action='store_true',
        help='show the arguments the launch file declares and exit',
    )
    parser.add_argument('package_name', help='package name, or the path of a launch file')
    parser.add_argument('rest', nargs='*', help='launch file name, then launch arguments <name>:=<value>')
    options = parser.parse_args(argv)
    rest = list(options.rest)
    file_name = None
    if not Path(options.package_name).is_file() and rest and ':=' not in rest[0]:
        file_name = rest.pop(0)
    try:
        path = locate(options.package_name, file_name)
        if options.show_args:
            sys.stdout.write(show_args(path))
            return 0
        arguments = parse_arguments(rest)
        with tempfile.TemporaryDirectory(prefix='launch_params_') as params_dir:
            interpreter = Interpreter(arguments, Path(params_dir))
            specs = interpreter.run(path)
            for message in interpreter.log_lines:
                print(f'[INFO] [launch.user]: {message}', flush=True)
            return runner.run(specs)
    except LaunchError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2

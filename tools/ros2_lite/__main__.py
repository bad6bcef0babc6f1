"""``./ros2 <command> <verb> ...``: ros2cli's everyday verbs on the PyPI route.

Each command is a package of this one (``topic``, ``node``, ...), each verb a module in it with
``DESCRIPTION``, ``add_arguments(parser)`` and ``main(args) -> int`` (ros2cli's command/verb
layout). Usage errors exit 2, runtime errors (unknown topic, node not found, bad YAML) print one
line and exit 1.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

COMMANDS = {
    'topic': ('Various topic related sub-commands', ['list', 'echo', 'pub', 'hz', 'info']),
    'node': ('Various node related sub-commands', ['list', 'info']),
    'param': ('Various param related sub-commands', ['list', 'get', 'set', 'describe', 'dump']),
    'service': ('Various service related sub-commands', ['list', 'call']),
    'action': ('Various action related sub-commands', ['list', 'send_goal']),
    'interface': ('Show information about ROS interfaces', ['show']),
    'run': ('Run a package specific executable (./run)', None),
    'bag': ('Record, play and inspect rosbag2 bags (mcap_bag record|play|info)', None),
}


class Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors: '<prog>: error: ... (see --help)', exit 2."""

    def error(self, message):
        sys.stderr.write(f'{self.prog}: error: {message} (see {self.prog} --help)\n')
        sys.exit(2)


def build_parser(selected: str | None = None) -> Parser:
    """The parser; only ``selected``'s verb modules are imported (fast start, no ROS import)."""
    parser = Parser(
        prog='ros2',
        description='ros2 is an extensible command-line tool for ROS 2 '
        '(the everyday verbs, on the PyPI route of this workspace).',
    )
    commands = parser.add_subparsers(dest='command', metavar='Commands', parser_class=Parser)
    for command, (summary, verbs) in COMMANDS.items():
        if verbs is None:
            sub = commands.add_parser(command, help=summary, description=summary)
            if command != selected:
                continue
            module = importlib.import_module(f'ros2_lite.{command}.main')
            module.add_arguments(sub)
            sub.set_defaults(main=module.main)
            continue
        sub = commands.add_parser(command, help=summary, description=summary)
        verb_parsers = sub.add_subparsers(dest='verb', metavar='Commands', parser_class=Parser)
        sub.set_defaults(main=None, command_parser=sub)
        for verb in verbs if command == selected else []:
            module = importlib.import_module(f'ros2_lite.{command}.{verb}')
            verb_parser = verb_parsers.add_parser(verb, help=module.DESCRIPTION, description=module.DESCRIPTION)
            module.add_arguments(verb_parser)
            verb_parser.set_defaults(main=module.main, verb_prog=verb_parser.prog)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ros2_lite.api import VerbError
    from ros2_lite.message_yaml import MessageYamlError

    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv[0] if argv else None)
    # `run` and `bag` hand their arguments on unparsed (their executables parse them).
    if argv and argv[0] in ('run', 'bag') and not (len(argv) == 2 and argv[1] in ('-h', '--help')):
        args = argparse.Namespace(command=argv[0], rest=argv[1:], verb_prog=f'ros2 {argv[0]}')
        main_fn = importlib.import_module(f'ros2_lite.{argv[0]}.main').delegate
        return main_fn(args)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.main is None:
        args.command_parser.print_help()
        return 2
    try:
        return args.main(args) or 0
    except (VerbError, MessageYamlError) as exc:
        sys.stderr.write(f'{getattr(args, "verb_prog", "ros2")}: {exc}\n')
        return 1
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:  # `./ros2 topic list | head`: the reader left
        sys.stdout = open(os.devnull, 'w')
        return 0


if __name__ == '__main__':
    sys.exit(main())

"""``ros2 action list [-t]``: action names, sorted; ``-t`` adds ``[type]``."""

from __future__ import annotations

from ros2_lite.api import add_spin_time, cli_node

DESCRIPTION = 'Output a list of action names'


def add_arguments(parser) -> None:
    parser.add_argument('-t', '--show-types', action='store_true', help='Additionally show the action type')
    parser.add_argument(
        '-c', '--count-actions', action='store_true', help='Only display the number of actions discovered'
    )
    add_spin_time(parser)


def main(args) -> int:
    from rclpy.action import get_action_names_and_types

    with cli_node(args.spin_time) as node:
        actions = sorted(get_action_names_and_types(node))
    if args.count_actions:
        print(len(actions))
        return 0
    for name, types in actions:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0

"""``ros2 service list [-t]``: service names, sorted; ``-t`` adds ``[type]``."""

from __future__ import annotations

from ros2_lite.api import add_spin_time, cli_node, is_hidden_name

DESCRIPTION = 'Output a list of available services'


def add_arguments(parser) -> None:
    parser.add_argument('-t', '--show-types', action='store_true', help='Additionally show the service type')
    parser.add_argument(
        '-c', '--count-services', action='store_true', help='Only display the number of services discovered'
    )
    parser.add_argument('--include-hidden-services', action='store_true', help='Consider hidden services as well')
    add_spin_time(parser)


def main(args) -> int:
    with cli_node(args.spin_time) as node:
        services = sorted(
            (name, types)
            for name, types in node.get_service_names_and_types()
            if args.include_hidden_services or not is_hidden_name(name)
        )
    if args.count_services:
        print(len(services))
        return 0
    for name, types in services:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0

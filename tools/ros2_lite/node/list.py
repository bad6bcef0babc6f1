"""``ros2 node list``: full node names, sorted (hidden nodes with ``-a``)."""

from __future__ import annotations

from ros2_lite.api import add_spin_time, cli_node, node_names

DESCRIPTION = 'Output a list of available nodes'


def add_arguments(parser) -> None:
    parser.add_argument('-a', '--all', action='store_true', help='Display all nodes even hidden ones')
    parser.add_argument('-c', '--count-nodes', action='store_true', help='Only display the number of nodes discovered')
    add_spin_time(parser)


def main(args) -> int:
    with cli_node(args.spin_time) as node:
        names = node_names(node, include_hidden=args.all)
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0

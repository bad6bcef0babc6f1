"""``ros2 node info NODE``: the node's subscribers, publishers, service servers/clients and
action servers/clients with their types, in ros2cli's layout."""

from __future__ import annotations

from ros2_lite.api import add_spin_time, cli_node, find_node, full_name, is_hidden_name

DESCRIPTION = 'Output information about a node'


def add_arguments(parser) -> None:
    parser.add_argument(
        'node_name',
        help='Fully qualified node name to request information with Subscribers, Publishers, Services and Actions',
    )
    parser.add_argument(
        '--include-hidden', action='store_true', help='Display hidden topics, services, and actions as well'
    )
    add_spin_time(parser)


def _print_section(title: str, names_and_types, include_hidden: bool) -> None:
    print(f'  {title}:')
    lines = [
        f"    {name}: {', '.join(types)}"
        for name, types in sorted(names_and_types)
        if include_hidden or not is_hidden_name(name)
    ]
    print(*lines, sep='\n')


def main(args) -> int:
    from rclpy.action import graph as action_graph

    with cli_node(args.spin_time) as node:
        name, namespace = find_node(node, args.node_name)
        sections = [
            ('Subscribers', node.get_subscriber_names_and_types_by_node(name, namespace)),
            ('Publishers', node.get_publisher_names_and_types_by_node(name, namespace)),
            ('Service Servers', node.get_service_names_and_types_by_node(name, namespace)),
            ('Service Clients', node.get_client_names_and_types_by_node(name, namespace)),
            ('Action Servers', action_graph.get_action_server_names_and_types_by_node(node, name, namespace)),
            ('Action Clients', action_graph.get_action_client_names_and_types_by_node(node, name, namespace)),
        ]
    print(full_name(args.node_name))
    for title, entries in sections:
        _print_section(title, entries, args.include_hidden)
    return 0

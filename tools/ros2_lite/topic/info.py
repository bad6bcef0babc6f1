"""``ros2 topic info TOPIC [-v]``: type and endpoint counts; ``-v`` every endpoint with its QoS."""

from __future__ import annotations

from ros2_lite.api import VerbError, add_spin_time, cli_node, full_name, topic_types, wait_for

DESCRIPTION = 'Print information about a topic'


def add_arguments(parser) -> None:
    parser.add_argument('topic_name', help="Name of the ROS topic to get info (e.g. '/chatter')")
    parser.add_argument(
        '-v',
        '--verbose',
        action='store_true',
        help='Prints detailed information like the node name, node namespace, topic type, '
        'GUID and QoS Profile of the publishers and subscribers to this topic',
    )
    add_spin_time(parser)


def main(args) -> int:
    topic = full_name(args.topic_name)
    with cli_node(args.spin_time) as node:
        types = topic_types(node, topic)
        if not types:
            raise VerbError(f"Unknown topic '{topic}'")
        # An endpoint can be discovered before its node's name (then _NODE_NAME_UNKNOWN_).
        wait_for(
            node,
            lambda: (
                not [
                    e
                    for e in node.get_publishers_info_by_topic(topic) + node.get_subscriptions_info_by_topic(topic)
                    if e.node_name == '_NODE_NAME_UNKNOWN_'
                ]
            ),
        )
        publishers = node.get_publishers_info_by_topic(topic)
        subscriptions = node.get_subscriptions_info_by_topic(topic)
    subscriptions = [s for s in subscriptions if not s.node_name.startswith('_ros2cli')]
    line_end = '\n' if args.verbose else ''
    print(f"Type: {', '.join(types)}{line_end}")
    print(f'Publisher count: {len(publishers)}{line_end}')
    if args.verbose:
        for info in publishers:
            print(f'{info}\n')
    print(f'Subscription count: {len(subscriptions)}{line_end}')
    if args.verbose:
        for info in subscriptions:
            print(f'{info}\n')
    return 0

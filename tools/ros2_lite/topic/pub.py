"""``ros2 topic pub TOPIC TYPE 'YAML' [--once|--times N|--rate R]``: publishes the message given
as (flow-style) YAML, missing fields defaulted. With --once/--times it first waits for a matching
subscription (ros2cli's ``--wait-matching-subscriptions`` default of 1) and, for a reliable
publisher, until every subscriber acknowledged the last message, so a one-shot command is not
lost to discovery."""

from __future__ import annotations

import time

from ros2_lite.api import VerbError, add_qos_arguments, cli_node, full_name, wait_for, DURABILITY, RELIABILITY
from ros2_lite.message_yaml import get_interface, message_from_yaml

DESCRIPTION = 'Publish a message to a topic'


def add_arguments(parser) -> None:
    parser.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    parser.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    parser.add_argument(
        'values',
        nargs='?',
        default='{}',
        help="Values to fill the message with in YAML format (e.g. 'data: Hello World'), "
        'otherwise the message will be published with default values',
    )
    parser.add_argument('-r', '--rate', type=float, default=1.0, help='Publishing rate in Hz (default: 1)')
    parser.add_argument(
        '-p',
        '--print',
        type=int,
        default=1,
        dest='print_nth',
        help='Only print every N-th published message (default: 1)',
    )
    group = parser.add_mutually_exclusive_group()
    group.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    group.add_argument('-t', '--times', type=int, default=0, help='Publish this number of times and then exit')
    parser.add_argument(
        '-w',
        '--wait-matching-subscriptions',
        type=int,
        default=None,
        help='Wait until finding the specified number of matching subscriptions. '
        'Defaults to 1 when using "-1"/"--once"/"--times", otherwise defaults to 0.',
    )
    parser.add_argument(
        '--max-wait-time-secs',
        type=float,
        default=None,
        help='Maximum time to wait for matching subscriptions (default: forever); exit 1 after it',
    )
    parser.add_argument(
        '--keep-alive',
        type=float,
        default=0.1,
        help='Keep publishing node alive for N seconds after the last msg (default: 0.1)',
    )
    parser.add_argument('-n', '--node-name', default=None, help='Name of the created publishing node')
    add_qos_arguments(parser, 'publisher')


def main(args) -> int:
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile

    if args.rate <= 0:
        raise VerbError('rate must be greater than zero')
    if args.times < 0:
        raise VerbError('--times must be positive')
    topic = full_name(args.topic_name)
    msg_class = get_interface(args.message_type, 'msg')
    msg = message_from_yaml(msg_class, args.values)
    times = 1 if args.once else args.times
    wait_count = args.wait_matching_subscriptions
    if wait_count is None:
        wait_count = 1 if times else 0
    qos = QoSProfile(
        depth=args.qos_depth or 1,
        reliability=RELIABILITY[args.qos_reliability or 'reliable'](),
        durability=DURABILITY[args.qos_durability or 'volatile'](),
    )
    with cli_node(0.0, name=args.node_name or 'ros2cli_pub') as node:
        publisher = node.create_publisher(msg_class, topic, qos)
        if wait_count > 0:
            print(f'Waiting for at least {wait_count} matching subscription(s)...', flush=True)
            timeout = float('inf') if args.max_wait_time_secs is None else args.max_wait_time_secs
            if not wait_for(node, lambda: publisher.get_subscription_count() >= wait_count, timeout):
                raise VerbError(
                    f"timed out after {args.max_wait_time_secs} s waiting for "
                    f"{wait_count} matching subscription(s) on '{topic}'"
                )
        print('publisher: beginning loop', flush=True)
        count = 0
        period = 1.0 / args.rate
        next_time = time.monotonic()
        while True:
            publisher.publish(msg)
            count += 1
            if args.print_nth and count % args.print_nth == 0:
                print(f'publishing #{count}: {msg!r}\n', flush=True)
            if times and count >= times:
                break
            next_time += period
            while time.monotonic() < next_time:
                node.executor_for_cli.spin_once(timeout_sec=max(0.0, min(0.05, next_time - time.monotonic())))
        if qos.reliability == RELIABILITY['reliable']():
            publisher.wait_for_all_acked(Duration(seconds=5.0))
        wait_for(node, lambda: False, args.keep_alive)
    return 0

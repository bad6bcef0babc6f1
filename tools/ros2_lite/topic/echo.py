"""``ros2 topic echo TOPIC [TYPE] [--once] [--field F] [--qos-...]``: every message in the block
YAML layout of ros2cli followed by ``---``; the subscription's QoS matches the publishers'
(best-effort publisher → best-effort, latched publisher → transient local) unless given."""

from __future__ import annotations

import time

from ros2_lite.api import (
    DISCOVERY_TIMEOUT_S,
    VerbError,
    add_qos_arguments,
    choose_qos,
    cli_node,
    full_name,
    topic_types,
)
from ros2_lite.message_yaml import DEFAULT_TRUNCATE_LENGTH, get_interface, value_to_text

DESCRIPTION = 'Output messages from a topic'


def add_arguments(parser) -> None:
    parser.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument(
        'message_type',
        nargs='?',
        help="Type of the ROS message (e.g. 'std_msgs/msg/String'); needed if the topic is not published yet",
    )
    add_qos_arguments(parser, 'subscription')
    parser.add_argument('--field', default=None, help='Echo a selected field of a message, e.g. pose.position.x')
    parser.add_argument('--once', action='store_true', help='Print the first message received and then exit')
    parser.add_argument(
        '--timeout',
        type=float,
        default=None,
        help='With --once: give up after this many seconds without a message (exit 1)',
    )
    parser.add_argument(
        '-l',
        '--truncate-length',
        type=int,
        default=DEFAULT_TRUNCATE_LENGTH,
        help='The length to truncate arrays, bytes, and strings to (default: 128)',
    )
    parser.add_argument(
        '-f',
        '--full-length',
        action='store_true',
        help='Output all elements for arrays, bytes, and strings (ignores --truncate-length)',
    )


def _select(msg, fields: list[str]):
    for field in fields:
        msg = getattr(msg, field)
    return msg


def main(args) -> int:
    topic = full_name(args.topic_name)
    fields = args.field.split('.') if args.field else []
    truncate = None if args.full_length else args.truncate_length
    with cli_node() as node:
        if args.message_type:
            type_name = args.message_type
        else:
            types = topic_types(node, topic, DISCOVERY_TIMEOUT_S)
            if not types:
                raise VerbError(
                    f"topic '{topic}' does not appear to be published yet; give its type: ros2 topic echo TOPIC TYPE"
                )
            if len(types) > 1:
                raise VerbError(f"topic '{topic}' has several types ({', '.join(types)}); give one")
            type_name = types[0]
        msg_class = get_interface(type_name, 'msg')
        try:
            _select(msg_class(), fields)
        except AttributeError:
            raise VerbError(f"Invalid field '{args.field}': {type_name} has no such field") from None
        qos = choose_qos(node, topic, args.qos_reliability, args.qos_durability, args.qos_depth or 10)
        received: list = []

        def on_message(msg):
            if args.once and received:
                return
            received.append(True)
            print(value_to_text(_select(msg, fields), truncate), end='---\n', flush=True)

        node.create_subscription(msg_class, topic, on_message, qos)
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not (args.once and received):
            if deadline is not None and time.monotonic() > deadline:
                raise VerbError(f"no message on '{topic}' within {args.timeout} s")
            node.executor_for_cli.spin_once(timeout_sec=0.1)
    return 0

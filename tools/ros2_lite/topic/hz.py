"""``ros2 topic hz TOPIC``: the receive rate over a sliding window, printed once a second in
ros2cli's format (``average rate: ...`` then min/max/std dev/window)."""

from __future__ import annotations

import math
import time
from collections import deque

from ros2_lite.api import VerbError, add_qos_arguments, choose_qos, cli_node, full_name, topic_types
from ros2_lite.message_yaml import get_interface

DESCRIPTION = 'Print the average publishing rate to screen'


def add_arguments(parser) -> None:
    parser.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument(
        '-w',
        '--window',
        type=int,
        default=10000,
        help='window size, in # of messages, for calculating rate (default: 10000)',
    )
    add_qos_arguments(parser, 'subscription')


def rate_statistics(stamps: list[float]) -> tuple[float, float, float, float, int] | None:
    """(rate, min, max, std dev of the intervals, window) from receive times; None below two."""
    if len(stamps) < 2:
        return None
    intervals = [b - a for a, b in zip(stamps, stamps[1:])]
    mean = sum(intervals) / len(intervals)
    if mean <= 0:
        return None
    std = math.sqrt(sum((d - mean) ** 2 for d in intervals) / len(intervals))
    return 1.0 / mean, min(intervals), max(intervals), std, len(intervals) + 1


def main(args) -> int:
    if args.window < 2:
        raise VerbError('--window must be at least 2')
    topic = full_name(args.topic_name)
    with cli_node() as node:
        types = topic_types(node, topic)
        if not types:
            raise VerbError(f"topic '{topic}' does not appear to be published yet")
        msg_class = get_interface(types[0], 'msg')
        qos = choose_qos(node, topic, args.qos_reliability, args.qos_durability, args.qos_depth or 10)
        stamps: deque[float] = deque(maxlen=args.window)
        node.create_subscription(msg_class, topic, lambda _m: stamps.append(time.monotonic()), qos, raw=True)
        next_print = time.monotonic() + 1.0
        while True:
            node.executor_for_cli.spin_once(timeout_sec=0.05)
            if time.monotonic() < next_print:
                continue
            next_print += 1.0
            stats = rate_statistics(list(stamps))
            if stats is None:
                continue
            rate, low, high, std, window = stats
            print(
                f'average rate: {rate:.3f}\n\tmin: {low:.3f}s max: {high:.3f}s std dev: {std:.5f}s window: {window}',
                flush=True,
            )

"""Command lines of ``record``, ``play`` and ``info``, mirroring ``ros2 bag``.

Every failure the user can cause (bad path, corrupt or truncated file, unknown type, existing
output) ends in one ``error: …`` line on stderr and exit code 1 — never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from .errors import BagError


def _split_ros_args(argv):
    """(argv for rclpy.init, our own arguments): ROS arguments are only those after --ros-args.

    rclpy's remove_ros_args would also take ``OLD:=NEW`` (deprecated remap syntax) from our
    own ``--remap OLD:=NEW``, so the ``--ros-args … [--]`` section is split off here.
    """
    argv = list(sys.argv if argv is None else argv)
    prog, rest = argv[:1], argv[1:]
    ours, ros = [], []
    i = 0
    while i < len(rest):
        if rest[i] == '--ros-args':
            j = i + 1
            while j < len(rest) and rest[j] != '--':
                j += 1
            ros += rest[i:j]
            i = j + 1
            continue
        ours.append(rest[i])
        i += 1
    return prog + ros, ours


def _fail(prog: str, exc: BaseException) -> int:
    print(f'{prog}: error: {exc}', file=sys.stderr)
    return 1


def record_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='record', description='Record topics to a rosbag2 MCAP bag.')
    p.add_argument('-o', '--output', help='bag directory (default rosbag2_YYYY_MM_DD-HH_MM_SS); '
                   'must not exist')
    p.add_argument('-a', '--all', action='store_true', help='record all topics (the default)')
    p.add_argument('--topics', nargs='+', default=[], metavar='T', help='topics to record')
    p.add_argument('--regex', '-e', default='', help='record topics matching this regex')
    p.add_argument('--exclude', '-x', default='', help='do not record topics matching this regex')
    p.add_argument('--include-hidden-topics', action='store_true')
    p.add_argument('--max-bag-size', type=int, default=0, metavar='BYTES',
                   help='split the bag when a file reaches this size (0: never)')
    p.add_argument('--max-bag-duration', type=float, default=0.0, metavar='S',
                   help='split the bag after this many seconds per file (0: never)')
    p.add_argument('--flush-interval', type=float, default=0.5, metavar='S',
                   help='close the open chunk this often; bounds what a SIGKILL loses (0.5)')
    p.add_argument('--poll-interval', type=float, default=0.2, metavar='S',
                   help='how often to look for new topics (0.2)')
    p.add_argument('--queue-depth', type=int, default=10000, help='subscription queue depth')
    p.add_argument('--compression', choices=('zstd', 'none'), default='zstd',
                   help='MCAP chunk compression (zstd)')
    p.add_argument('--chunk-size', type=int, default=1024 * 1024, metavar='BYTES')
    return p


def record_main(argv=None) -> int:
    full, args_only = _split_ros_args(argv)
    args = record_parser().parse_args(args_only)
    try:
        from .bag_writer import BagWriter, default_bag_name
        from .topic_filter import TopicSelection
        if args.max_bag_duration < 0 or args.max_bag_size < 0:
            raise BagError('--max-bag-size and --max-bag-duration must be >= 0')
        if args.queue_depth < 1 or args.chunk_size < 1:
            raise BagError('--queue-depth and --chunk-size must be >= 1')
        selection = TopicSelection(args.topics, args.regex, args.exclude, args.all,
                                   args.include_hidden_topics)
        output = args.output or default_bag_name()
        writer = BagWriter(output, max_bag_size=args.max_bag_size,
                           max_bag_duration_ns=int(args.max_bag_duration * 1e9),
                           chunk_size=args.chunk_size, compression=args.compression)
    except BagError as exc:
        return _fail('record', exc)
    from .recorder import Recorder
    from .ros_runtime import run

    def factory():
        try:
            return Recorder(writer, selection, poll_interval=args.poll_interval,
                            flush_interval=args.flush_interval, queue_depth=args.queue_depth)
        except BaseException:
            writer.close()
            raise
    return run(factory, args=full, name='record')


def play_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='play', description='Replay a rosbag2 MCAP bag.')
    p.add_argument('bag', help='bag directory or .mcap file')
    p.add_argument('--rate', '-r', type=float, default=1.0, help='playback speed factor')
    p.add_argument('--clock', action='store_true', help='publish /clock with the bag time')
    p.add_argument('--topics', nargs='+', default=None, metavar='T', help='topics to play')
    p.add_argument('--remap', '-m', nargs='+', default=[], metavar='OLD:=NEW',
                   help='publish topic OLD as NEW')
    p.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                   help='skip the first S seconds of the bag')
    p.add_argument('--loop', '-l', action='store_true', help='play in a loop until stopped')
    p.add_argument('--wait-for-subscribers', type=float, default=1.0, metavar='S',
                   help='wait up to S s until every topic has a subscriber (1.0)')
    p.add_argument('--delay', '-d', type=float, default=0.0, metavar='S',
                   help='sleep S s before playing')
    p.add_argument('--recover', action='store_true',
                   help='read a truncated file (recorder killed) up to its last complete chunk')
    p.add_argument('--queue-depth', type=int, default=1000, help='publisher queue depth')
    return p


def play_main(argv=None) -> int:
    full, args_only = _split_ros_args(argv)
    args = play_parser().parse_args(args_only)
    try:
        from .bag_reader import BagReader
        from .topic_filter import absolute, parse_remaps
        reader = BagReader(args.bag, recover=args.recover)
        topics = None if args.topics is None else [absolute(t) for t in args.topics]
        remaps = parse_remaps(args.remap)
        if args.queue_depth < 1:
            raise BagError('--queue-depth must be >= 1')
        # Check the whole bag is readable before publishing anything.
        from .ros_runtime import message_class
        missing = [t for t in topics or () if t not in reader.topics]
        if missing:
            raise BagError(f'topics not in the bag: {", ".join(missing)}')
        for name in topics or reader.topics:
            message_class(reader.topics[name].type)
    except BagError as exc:
        return _fail('play', exc)
    from .player import Player
    from .ros_runtime import run
    return run(lambda: Player(reader, rate=args.rate, topics=topics, remaps=remaps,
                              start_offset=args.start_offset, loop=args.loop, clock=args.clock,
                              wait_for_subscribers=args.wait_for_subscribers, delay=args.delay,
                              queue_depth=args.queue_depth),
               args=full, name='play')


def info_main(argv=None) -> int:
    _full, args_only = _split_ros_args(argv)
    p = argparse.ArgumentParser(prog='info', description='Print a summary of a bag.')
    p.add_argument('bag', help='bag directory or .mcap file')
    p.add_argument('--recover', action='store_true',
                   help='summarise a truncated file up to its last complete chunk')
    args = p.parse_args(args_only)
    try:
        from .bag_reader import BagReader
        from .info_text import format_info
        if not os.path.exists(args.bag):
            raise BagError(f'{args.bag}: no such bag (not a directory or file)')
        print(format_info(BagReader(args.bag, recover=args.recover)))
    except BagError as exc:
        return _fail('info', exc)
    return 0


"""Command lines of ``record``, ``play`` and ``info``: those of ``ros2 bag`` (Jazzy).

The options of ``ros2 bag record|play|info`` that apply to topics in MCAP bags are accepted with
their ros2 bag meanings (positional topics, ``-s mcap``, ``--all-topics``, ``--exclude-regex``,
``--exclude-topics``, ``--start-paused``, ``--clock [HZ]``, ``--playback-duration``, ``info -t``
and ``-v``, …), besides this tool's own (``--flush-interval``, ``--recover``, ``--verify``, …);
the package README lists them and the few ros2 bag options not provided.

Every failure the user can cause ends in one ``<tool>: error: …`` line on stderr, never a
traceback, and an exit code that says whose fault it is:

* 2 — usage: an unknown option, a bad option value (non-finite, negative, out of range), an invalid
  regex or remap, a topic that is not in the bag;
* 1 — run time: a missing, corrupt or truncated bag, an existing output, a full disk.

``info`` and ``play`` verify every chunk (CRCs and counts) of bags up to
:data:`~mcap_bag.bag_reader.VERIFY_DEFAULT_MAX_BYTES` before printing or publishing anything;
larger bags are checked as they are read (each chunk's CRC before its messages are used) unless
``--verify`` asks for the full check first.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

from .errors import BagError, UsageError

USAGE_EXIT = 2
RUNTIME_EXIT = 1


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
    return USAGE_EXIT if isinstance(exc, UsageError) else RUNTIME_EXIT


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (``prog: error: …``) and exit code 2."""

    def error(self, message: str):
        print(f'{self.prog}: error: {message} (see --help)', file=sys.stderr)
        sys.exit(USAGE_EXIT)


def number(kind=float, low: float | None = None, high: float | None = None, low_open: bool = False):
    """An argparse ``type`` accepting finite numbers in [low, high] (or (low, high] if low_open).

    Returns the converter; it raises ``argparse.ArgumentTypeError`` (a one-line usage error) for
    text that is not a number, NaN, an infinity, or a value out of range.
    """
    if low is None:
        bounds = '' if high is None else f' <= {high}'
    elif high is None:
        bounds = f' > {low}' if low_open else f' >= {low}'
    else:
        bounds = f' in {"(" if low_open else "["}{low}, {high}]'

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected a finite number{bounds}, got {text!r}') from None
        ok = math.isfinite(value)
        if ok and low is not None:
            ok = value > low if low_open else value >= low
        if ok and high is not None:
            ok = value <= high
        if not ok:
            raise argparse.ArgumentTypeError(f'expected a finite number{bounds}, got {text!r}')
        return value

    convert.__name__ = kind.__name__  # argparse names the type in its messages
    return convert


# The verbs' --help descriptions (argparse reflows them; {verify_limit}: the size verified up front).
RECORD_DESCRIPTION = """Record topics to a rosbag2 MCAP bag, with ros2 bag record's command line. Without a topic
selection every topic is recorded. On a terminal SPACE pauses/resumes. Exit codes: 0 stopped cleanly, 1 run-time
failure (existing output, disk full), 2 usage error."""
PLAY_DESCRIPTION = """Replay a rosbag2 MCAP bag, with ros2 bag play's command line. On a terminal: SPACE
pauses/resumes, the right arrow plays the next message while paused, up/down change the rate by 0.1. Bags up to
{verify_limit} are verified (every chunk's CRC and the index counts) before anything is published; larger ones chunk
by chunk as they are played. Exit codes: 0 played, 1 unreadable or damaged bag, 2 usage error."""
INFO_DESCRIPTION = """Print a summary of a bag, as ros2 bag info does. Bags up to {verify_limit} are verified first
(every chunk read, CRCs and counts checked); larger ones only with --verify (their summary CRC is always checked).
Exit codes: 0 readable, 1 unreadable or damaged, 2 usage error."""

STORAGE_IDS = ('mcap',)
LOG_LEVELS = ('debug', 'info', 'warn', 'error', 'fatal')


def _with_log_level(ros_argv: list, level: str | None) -> list:
    """rclpy's arguments plus ``--ros-args --log-level LEVEL`` for ros2 bag's ``--log-level``."""
    return ros_argv if level is None else ros_argv + ['--ros-args', '--log-level', level]


def _storage_id(text: str) -> str:
    """argparse ``type`` of ``-s/--storage``: only ``mcap`` (ros2 bag also knows sqlite3)."""
    if text not in STORAGE_IDS:
        raise argparse.ArgumentTypeError(f'storage {text!r} is not supported: this tool reads and writes only mcap')
    return text


def record_parser() -> argparse.ArgumentParser:
    """The options of ``ros2 bag record`` (Jazzy) that apply to MCAP, plus this tool's own."""
    p = OneLineParser(prog='record', description=RECORD_DESCRIPTION)
    p.add_argument('-o', '--output', help='bag directory (default rosbag2_YYYY_MM_DD-HH_MM_SS); must not exist')
    p.add_argument('-s', '--storage', type=_storage_id, default='mcap', help='storage id; only mcap (the default)')
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        'topics_positional', nargs='*', default=[], metavar='TOPIC', help='topics to record (as --topics)'
    )
    group.add_argument('--topics', nargs='+', default=[], metavar='T', help='topics to record')
    p.add_argument(
        '--topic-types', nargs='+', default=[], metavar='TYPE', help='record topics of these types (pkg/msg/Type)'
    )
    p.add_argument(
        '-a', '--all', action='store_true', help='record all topics (except hidden ones); overrides --topics, --regex'
    )
    p.add_argument('--all-topics', action='store_true', help='the same as --all')
    p.add_argument('-e', '--regex', default='', help='record topics matching this regex')
    p.add_argument(
        '--exclude-regex',
        '--exclude',
        '-x',
        dest='exclude_regex',
        default='',
        help='do not record topics matching this regex (on top of every selection)',
    )
    p.add_argument('--exclude-topics', nargs='+', default=[], metavar='T', help='do not record these topics')
    p.add_argument(
        '--exclude-topic-types', nargs='+', default=[], metavar='TYPE', help='do not record topics of these types'
    )
    p.add_argument(
        '--include-hidden-topics', action='store_true', help='also record hidden topics (a name part starting with _)'
    )
    p.add_argument(
        '--qos-profile-overrides-path',
        metavar='YAML',
        help='QoS profiles of the subscriptions, per topic (ros2 bag format)',
    )
    for flags, kind, metavar, when in (
        (('-b', '--max-bag-size'), int, 'BYTES', 'when a file reaches this size'),
        (('-d', '--max-bag-duration'), float, 'S', 'after this many seconds per file'),
    ):
        p.add_argument(
            *flags, type=number(kind, 0), default=kind(0), metavar=metavar, help=f'split the bag {when} (0: never)'
        )
    p.add_argument(
        '--start-paused', action='store_true', help='start paused: nothing is written until SPACE is pressed'
    )
    p.add_argument('--disable-keyboard-controls', action='store_true', help='do not read keys from the terminal')
    p.add_argument(
        '--use-sim-time',
        action='store_true',
        help='stamp messages with /clock time; nothing is written before the first /clock message',
    )
    p.add_argument('--node-name', default='mcap_bag_recorder', help='recorder node name')
    p.add_argument('--log-level', choices=LOG_LEVELS, default=None, help='logging level')
    p.add_argument(
        '--compression-mode',
        choices=('none', 'file', 'message'),
        default='none',
        help='rosbag2 file/message compression: only none (MCAP chunks are compressed, see --compression)',
    )
    p.add_argument(
        '--compression-format',
        choices=('zstd',),
        default='',
        help='with --compression-mode; not supported (see --compression)',
    )
    p.add_argument(
        '-p',
        '--polling-interval',
        type=number(int, 0, 10000, low_open=True),
        default=None,
        metavar='MS',
        help='how often to look for new topics, in ms (as --poll-interval)',
    )
    for flag, default, text in (
        ('--flush-interval', 0.5, 'close the open chunk this often; bounds what a SIGKILL loses'),
        ('--poll-interval', 0.2, 'how often to look for new topics'),
    ):
        p.add_argument(
            flag,
            type=number(float, 0.0, 10.0, low_open=True),
            default=default,
            metavar='S',
            help=f'{text} (%(default)s)',
        )
    p.add_argument('--queue-depth', type=number(int, 1), default=10000, help='subscription queue depth')
    p.add_argument('--compression', choices=('zstd', 'none'), default='zstd', help='MCAP chunk compression (zstd)')
    p.add_argument('--chunk-size', type=number(int, 1), default=1024 * 1024, metavar='BYTES')
    return p


def _check_record_args(args) -> None:
    """UsageError for combinations ros2 bag record refuses (or this recorder cannot honour)."""
    if args.compression_format and args.compression_mode == 'none':
        raise UsageError('cannot specify --compression-format without a --compression-mode')
    if args.compression_mode != 'none':
        raise UsageError(
            f'--compression-mode {args.compression_mode} is not supported: MCAP '
            'chunks are compressed (--compression zstd, the default)'
        )


def record_main(argv=None) -> int:
    full, args_only = _split_ros_args(argv)
    args = record_parser().parse_args(args_only)
    topics = args.topics_positional or args.topics
    try:
        from .bag_writer import BagWriter, default_bag_name
        from .ros_runtime import check_params_files, load_qos_overrides
        from .topic_filter import TopicSelection

        check_params_files(full)
        _check_record_args(args)
        try:
            selection = TopicSelection(
                topics,
                args.regex,
                args.exclude_regex,
                args.all or args.all_topics,
                args.include_hidden_topics,
                exclude_topics=args.exclude_topics,
                topic_types=args.topic_types,
                exclude_topic_types=args.exclude_topic_types,
            )
        except BagError as exc:
            raise UsageError(str(exc)) from None
        qos_overrides = load_qos_overrides(args.qos_profile_overrides_path)
        output = args.output or default_bag_name()
        writer = BagWriter(
            output,
            max_bag_size=args.max_bag_size,
            max_bag_duration_ns=int(args.max_bag_duration * 1e9),
            chunk_size=args.chunk_size,
            compression=args.compression,
        )
    except BagError as exc:
        return _fail('record', exc)
    from .recorder import Recorder
    from .ros_runtime import run

    poll = args.poll_interval if args.polling_interval is None else args.polling_interval / 1000
    started = []

    def factory():
        started.append(True)
        try:
            return Recorder(
                writer,
                selection,
                poll_interval=poll,
                flush_interval=args.flush_interval,
                queue_depth=args.queue_depth,
                start_paused=args.start_paused,
                use_sim_time=args.use_sim_time,
                qos_overrides=qos_overrides,
                keyboard_controls=not args.disable_keyboard_controls,
                node_name=args.node_name,
            )
        except BaseException:
            writer.discard()  # nothing recorded: leave no directory to block a rerun
            raise

    try:
        return run(factory, args=_with_log_level(full, args.log_level), name='record')
    finally:
        if not started:  # rclpy refused the ROS arguments
            writer.discard()


def _clock_rate(text: str) -> float:
    """argparse ``type`` of ``--clock [HZ]``: a finite rate > 0."""
    return number(float, 0.0, low_open=True)(text)


def _bag_reading_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """The parser of a verb that reads one bag (play, info): its ``bag`` and ``-s/--storage``."""
    p = OneLineParser(prog=prog, description=description)
    p.add_argument('bag', help='bag directory or .mcap file')
    p.add_argument('-s', '--storage', type=_storage_id, default='mcap', help='storage id; only mcap')
    return p


def play_parser() -> argparse.ArgumentParser:
    """The options of ``ros2 bag play`` (Jazzy) for topics, plus this tool's own."""
    p = _bag_reading_parser('play', PLAY_DESCRIPTION.format(verify_limit=_verify_limit_text()))
    p.add_argument('--rate', '-r', type=number(float, 0.0, low_open=True), default=1.0, help='playback speed factor')
    p.add_argument(
        '--clock',
        type=_clock_rate,
        nargs='?',
        const=40.0,
        default=0.0,
        metavar='HZ',
        help='publish /clock with the bag time at HZ (40 without a value); the bag\'s own /clock is then not played',
    )
    p.add_argument('--topics', nargs='+', default=None, metavar='T', help='topics to play')
    p.add_argument('-e', '--regex', default='', help='play only topics matching this regex')
    p.add_argument('-x', '--exclude-regex', default='', help='do not play topics matching this regex')
    p.add_argument('--exclude-topics', nargs='+', default=[], metavar='T', help='do not play these topics')
    p.add_argument(
        '--qos-profile-overrides-path',
        metavar='YAML',
        help='QoS profiles of the publishers, per topic (ros2 bag format)',
    )
    p.add_argument('--remap', '-m', nargs='+', default=[], metavar='OLD:=NEW', help='publish topic OLD as NEW')
    p.add_argument(
        '--start-offset', type=number(float, 0.0), default=0.0, metavar='S', help='skip the first S seconds of the bag'
    )
    p.add_argument(
        '--playback-duration',
        type=number(float),
        default=-1.0,
        metavar='S',
        help='play S seconds of bag time (from the start offset); negative: all',
    )
    until = p.add_mutually_exclusive_group()
    for unit, kind, metavar in (('sec', float, 'S'), ('nsec', int, 'NS')):
        until.add_argument(
            f'--playback-until-{unit}',
            type=number(kind),
            default=kind(-1),
            metavar=metavar,
            help=f'stop at this bag time ({metavar.lower()} since the epoch); negative: no limit',
        )
    p.add_argument('--log-level', choices=LOG_LEVELS, default=None, help='logging level')
    p.add_argument(
        '-p',
        '--start-paused',
        action='store_true',
        help='start paused (SPACE resumes, the right arrow plays one message)',
    )
    p.add_argument('--disable-keyboard-controls', action='store_true', help='do not read keys from the terminal')
    p.add_argument('--loop', '-l', action='store_true', help='play in a loop until stopped')
    p.add_argument(
        '--wait-for-subscribers',
        type=number(float, 0.0),
        default=1.0,
        metavar='S',
        help='wait up to S s until every topic has a subscriber (1.0)',
    )
    p.add_argument(
        '--delay', '-d', type=number(float, 0.0), default=0.0, metavar='S', help='sleep S s before playing (each loop)'
    )
    p.add_argument(
        '--recover',
        action='store_true',
        help='read a truncated file (recorder killed, or stopped by a full disk) up to its last complete chunk',
    )
    p.add_argument('--queue-depth', type=number(int, 1), default=1000, help='publisher queue depth')
    p.add_argument('--verify', action='store_true', help='verify every chunk before playing, whatever the bag size')
    p.add_argument(
        '--no-verify',
        action='store_true',
        help='skip the up-front check (chunks are still CRC-checked as they are read)',
    )
    return p


def _verify_limit_text() -> str:
    from .bag_reader import VERIFY_DEFAULT_MAX_BYTES

    return f'{VERIFY_DEFAULT_MAX_BYTES // (1024 * 1024)} MiB'


def _check_verify_flags(args) -> None:
    """UsageError when both ``--verify`` and ``--no-verify`` are given (play, info)."""
    if args.verify and args.no_verify:
        raise UsageError('--verify and --no-verify exclude each other')


def _should_verify(reader, args) -> bool:
    from .bag_reader import VERIFY_DEFAULT_MAX_BYTES

    if args.verify:
        return True
    return not args.no_verify and reader.size <= VERIFY_DEFAULT_MAX_BYTES


def _planned_count(reader, topics, start_ns: int, until_ns: int | None) -> str:
    """How many messages play will publish (one pass), as the banner prints it."""
    from .bag_reader import VERIFY_DEFAULT_MAX_BYTES

    total = sum(reader.topics[t].message_count for t in topics)
    if start_ns <= reader.start_ns and until_ns is None:
        return str(total)
    if reader.size > VERIFY_DEFAULT_MAX_BYTES:
        return f'up to {total}'  # counting would read the whole bag once more
    return str(
        sum(1 for _t, log_ns, _p, _d in reader.messages(topics, start_ns) if until_ns is None or log_ns <= until_ns)
    )


def play_main(argv=None) -> int:
    full, args_only = _split_ros_args(argv)
    args = play_parser().parse_args(args_only)
    try:
        from .bag_reader import BagReader
        from .ros_runtime import load_qos_overrides
        from .topic_filter import absolute, parse_remaps, playback_topics

        _check_verify_flags(args)
        listed = None if args.topics is None else [absolute(t) for t in args.topics]
        try:
            remaps = parse_remaps(args.remap)
            playback_topics({}, regex=args.regex, exclude_regex=args.exclude_regex)
        except BagError as exc:
            raise UsageError(str(exc)) from None
        qos_overrides = load_qos_overrides(args.qos_profile_overrides_path)
        reader = BagReader(args.bag, recover=args.recover)
        # Check the whole bag is readable before publishing anything.
        from .ros_runtime import message_class

        missing = [t for t in listed or () if t not in reader.topics]
        if missing:
            raise UsageError(f'topics not in the bag: {", ".join(missing)}')
        exclude = list(args.exclude_topics) + (['/clock'] if args.clock else [])
        topics = playback_topics(
            {name: t.type for name, t in reader.topics.items()}, listed, args.regex, args.exclude_regex, exclude
        )
        for name in topics:
            message_class(reader.topics[name].type)
        if _should_verify(reader, args):
            reader.verify()
        start_ns = reader.start_ns + int(args.start_offset * 1e9)
        from .playback_clock import play_until_ns

        until_absolute = (
            int(args.playback_until_sec * 1e9) if args.playback_until_sec >= 0 else args.playback_until_nsec
        )
        until_ns = play_until_ns(start_ns, args.playback_duration, until_absolute)
        planned = _planned_count(reader, topics, start_ns, until_ns)
    except BagError as exc:
        return _fail('play', exc)
    from robot_common.keywords import keywords_from

    from .player import Player
    from .ros_runtime import run

    return run(
        lambda: Player(
            reader,
            topics=topics,
            remaps=remaps,
            clock_hz=args.clock,
            until_ns=until_ns,
            qos_overrides=qos_overrides,
            keyboard_controls=not args.disable_keyboard_controls,
            planned_count=planned,
            **keywords_from(
                args, 'rate', 'start_offset', 'loop', 'wait_for_subscribers', 'delay', 'queue_depth', 'start_paused'
            ),
        ),
        args=_with_log_level(full, args.log_level),
        name='play',
    )


def info_parser() -> argparse.ArgumentParser:
    p = _bag_reading_parser('info', INFO_DESCRIPTION.format(verify_limit=_verify_limit_text()))
    p.add_argument('-t', '--topic-name', action='store_true', help='only print topic names')
    p.add_argument('-v', '--verbose', action='store_true', help='print request/response counts of recorded services')
    p.add_argument('--recover', action='store_true', help='summarise a truncated file up to its last complete chunk')
    p.add_argument('--verify', action='store_true', help='read and check every chunk, whatever the bag size')
    p.add_argument('--no-verify', action='store_true', help='print the summary without reading the chunks')
    return p


def info_main(argv=None) -> int:
    _full, args_only = _split_ros_args(argv)
    args = info_parser().parse_args(args_only)
    try:
        from .bag_reader import BagReader
        from .info_text import format_info, topic_names

        _check_verify_flags(args)
        if not os.path.exists(args.bag):
            raise BagError(f'{args.bag}: no such bag (not a directory or file)')
        reader = BagReader(args.bag, recover=args.recover)
        verified = _should_verify(reader, args)
        if verified:
            reader.verify()
        if args.topic_name and args.verbose:
            print("Warning! You have set both the '-t' and '-v' parameters. The '-t' parameter will be ignored.")
        if args.topic_name and not args.verbose:
            text = topic_names(reader)
        else:
            text = format_info(reader, verbose=args.verbose)
    except BagError as exc:
        return _fail('info', exc)
    if not verified:
        print('info: note: chunk data not verified (use --verify to read every chunk)', file=sys.stderr)
    if not text:  # info -t of a bag without topics prints nothing, as ros2 bag
        return 0
    return _print_to_pipe(text)


def _print_to_pipe(text: str) -> int:
    """Print to stdout; a reader that goes away (``| head``) ends the output quietly, exit 0."""
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        # Python flushes stdout again at exit; point it at /dev/null so that cannot fail.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return 0

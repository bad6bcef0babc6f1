"""``ros2 topic list [-t]``: one topic a line, sorted; ``-t`` adds ``[type]``."""

from __future__ import annotations

from ros2_lite.api import add_spin_time, cli_node, is_hidden_name

DESCRIPTION = 'Output a list of available topics'


def add_arguments(parser) -> None:
    parser.add_argument('-t', '--show-types', action='store_true', help='Additionally show the topic type')
    parser.add_argument(
        '-c', '--count-topics', action='store_true', help='Only display the number of topics discovered'
    )
    parser.add_argument('--include-hidden-topics', action='store_true', help='Consider hidden topics as well')
    add_spin_time(parser)


def main(args) -> int:
    with cli_node(args.spin_time) as node:
        topics = sorted(
            (name, types)
            for name, types in node.get_topic_names_and_types()
            if args.include_hidden_topics or not is_hidden_name(name)
        )
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0

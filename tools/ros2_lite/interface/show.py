"""``ros2 interface show TYPE``: the .msg/.srv/.action definition from the ament index, with the
definitions of nested types indented by tabs below each field (comments kept at the top level only),
as ros2interface shows it."""

from __future__ import annotations

import os
import re
from pathlib import Path

from mcap_bag.msg_definitions import PRIMITIVES  # the one list of .msg primitive type names
from ros2_lite.api import VerbError

DESCRIPTION = 'Output the interface definition'
FIELD = re.compile(r'^\s*([A-Za-z][\w/]*)(?:<=\d+)?(\[[^\]]*\])?\s+\w+')


def add_arguments(parser) -> None:
    parser.add_argument('type', help="Show an interface definition (e.g. 'example_interfaces/msg/String')")
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        '--all-comments', action='store_true', help='Show all comments, including for nested interface definitions'
    )
    group.add_argument('--no-comments', action='store_true', help='Show no comments or whitespace')


def find_definition(type_name: str) -> Path:
    """The definition file of ``pkg/kind/Name`` on AMENT_PREFIX_PATH; raises VerbError."""
    parts = type_name.strip('/').split('/')
    if len(parts) != 3 or parts[1] not in ('msg', 'srv', 'action') or not all(parts):
        raise VerbError(f"Invalid type '{type_name}': expected pkg/msg/Name, pkg/srv/Name or pkg/action/Name")
    package, kind, name = parts
    for prefix in filter(None, os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)):
        path = Path(prefix) / 'share' / package / kind / f'{name}.{kind}'
        if path.is_file():
            return path
    raise VerbError(f"Unknown interface '{type_name}'")


def _strip_comment(line: str) -> str:
    return line.split('#', 1)[0].rstrip() if not re.search(r"string\S*\s+\w+\s*=", line) else line.rstrip()


def expand(lines: list[str], package: str, depth: int, keep_comments: bool, all_comments: bool) -> list[str]:
    out = []
    for line in lines:
        text = line.rstrip('\n')
        if not keep_comments:
            text = _strip_comment(text)
            if not text.strip():
                continue
        out.append('\t' * depth + text)
        match = FIELD.match(_strip_comment(text))
        if not match or '=' in _strip_comment(text).split(match.group(0), 1)[-1][:1]:
            continue
        base = match.group(1)
        if base in PRIMITIVES or base.isupper():
            continue
        nested_pkg, nested_name = (
            base.split('/', 1) if '/' in base else (('std_msgs', 'Header') if base == 'Header' else (package, base))
        )
        try:
            path = find_definition(f'{nested_pkg}/msg/{nested_name}')
        except VerbError:
            continue
        nested = path.read_text(encoding='utf-8').splitlines()
        out += expand(nested, nested_pkg, depth + 1, all_comments, all_comments)
    return out


def main(args) -> int:
    path = find_definition(args.type)
    package = args.type.strip('/').split('/')[0]
    lines = path.read_text(encoding='utf-8').splitlines()
    print('\n'.join(expand(lines, package, 0, not args.no_comments, args.all_comments)))
    return 0

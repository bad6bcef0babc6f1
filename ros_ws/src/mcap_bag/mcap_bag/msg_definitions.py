"""Full ``ros2msg`` schema text for a message type, as rosbag2 embeds it in MCAP.

Implements rosbag2's ``LocalMessageDefinitionSource`` (docs/architecture.md §4.3): the
root ``.msg`` file verbatim, then every dependency once, depth-first, the dependencies of one
file in sorted order, each preceded by ``\\n`` + 80 ``=`` + ``\\nMSG: pkg/Type\\n``. Files are
found through the ament index (``share/<pkg>/msg/<Type>.msg``) so the text is the installed one
(Jazzy's ``Range`` has ``variance``). The type hash (RIHS01) is read from the ``.json`` type
description rosidl installs next to the ``.msg``.
"""

from __future__ import annotations

import json
import os
import re
from functools import lru_cache
from typing import Callable

from .errors import BagError

DELIMITER = '=' * 80
PRIMITIVES = frozenset(
    {
        'bool',
        'byte',
        'char',
        'float32',
        'float64',
        'int8',
        'uint8',
        'int16',
        'uint16',
        'int32',
        'uint32',
        'int64',
        'uint64',
        'string',
        'wstring',
        'time',
        'duration',
    }
)
_TYPE_RE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$')


def split_type(type_name: str) -> tuple[str, str]:
    """(package, Type) of ``pkg/msg/Type`` or ``pkg/Type``; BagError for anything else."""
    match = _TYPE_RE.match(type_name.strip())
    if not match:
        raise BagError(f'not a message type name: {type_name!r} (expected pkg/msg/Type)')
    return match.group(1), match.group(2)


def ament_share_directory(package: str) -> str:
    """``share/<package>`` from AMENT_PREFIX_PATH, without importing ament_index_python's errors."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:  # ament_index_python not installed: search AMENT_PREFIX_PATH directly
        for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
            candidate = os.path.join(prefix, 'share', package)
            if prefix and os.path.isdir(candidate):
                return candidate
        raise BagError(f'unknown message package {package!r} (not on AMENT_PREFIX_PATH)') from None
    try:
        return get_package_share_directory(package)
    except PackageNotFoundError:
        raise BagError(f'unknown message package {package!r} (not on AMENT_PREFIX_PATH)') from None


def msg_path(type_name: str, share_dir: Callable[[str], str] = ament_share_directory) -> str:
    package, name = split_type(type_name)
    path = os.path.join(share_dir(package), 'msg', name + '.msg')
    if not os.path.isfile(path):
        raise BagError(f'unknown message type {type_name!r}: no {path}')
    return path


def dependencies(text: str, package: str) -> list[str]:
    """Sorted ``pkg/Type`` names of the non-primitive field types of one ``.msg`` text."""
    found = set()
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        base = re.split(r'[\[<]', field_type, maxsplit=1)[0]
        if base in PRIMITIVES:
            continue
        if '/' in base:
            dep_package, dep_name = split_type(base)
        else:
            dep_package, dep_name = package, base
        found.add(f'{dep_package}/{dep_name}')
    return sorted(found)


def full_text(type_name: str, share_dir: Callable[[str], str] = ament_share_directory) -> str:
    """The concatenated ``ros2msg`` definition of ``type_name`` and all its dependencies."""
    seen: set[str] = set()

    def append(name: str) -> str:
        package, _ = split_type(name)
        with open(msg_path(name, share_dir), encoding='utf-8') as handle:
            text = handle.read()
        result = text
        for dep in dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                result += '\n' + DELIMITER + '\nMSG: ' + dep + '\n' + append(dep)
        return result

    return append(type_name)


@lru_cache(maxsize=None)
def cached_full_text(type_name: str) -> str:
    return full_text(type_name)


def type_hash(type_name: str, share_dir: Callable[[str], str] = ament_share_directory) -> str:
    """The ``RIHS01_…`` hash rosidl generated for ``type_name``, or ``""`` if none is installed."""
    package, name = split_type(type_name)
    try:
        path = os.path.join(share_dir(package), 'msg', name + '.json')
        with open(path, encoding='utf-8') as handle:
            description = json.load(handle)
    except (BagError, OSError, ValueError):
        return ''
    wanted = f'{package}/msg/{name}'
    for entry in description.get('type_hashes', []):
        if entry.get('type_name') == wanted:
            return str(entry.get('hash_string', ''))
    return ''

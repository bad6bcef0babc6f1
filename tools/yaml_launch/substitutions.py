"""Substitutions of the launch frontends: ``$(name arg ...)`` inside attribute strings.

The grammar (launch ``frontend/grammar.lark``): a string is literal text and substitutions; a
substitution's arguments are separated by spaces, each one plain text, a nested substitution, or a
``'...'`` / ``"..."`` quoted string that may itself hold substitutions.
"""

from __future__ import annotations

import os
import random
import re
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Union

from . import schema


class SubstitutionSyntaxError(ValueError):
    """A malformed ``$(...)``: the message says what is wrong."""


@dataclass
class Sub:
    """A parsed substitution: its name and its arguments (each a list of parts)."""

    name: str
    args: list


Part = Union[str, Sub]


def parse(text: str) -> list[Part]:
    """The parts (literal strings and :class:`Sub`) of ``text``; raises SubstitutionSyntaxError."""
    parts, pos = _parse_text(text, 0, stop='')
    return parts


def has_substitutions(text: str) -> bool:
    return '$(' in text


def _parse_text(text: str, pos: int, stop: str) -> tuple[list[Part], int]:
    """Literal text and substitutions up to the ``stop`` character (or the end when empty)."""
    parts: list[Part] = []
    buf: list[str] = []
    while pos < len(text):
        if stop and text[pos] == stop:
            break
        if text.startswith('$(', pos):
            if buf:
                parts.append(''.join(buf))
                buf = []
            sub, pos = _parse_sub(text, pos + 2)
            parts.append(sub)
            continue
        buf.append(text[pos])
        pos += 1
    else:
        if stop:
            raise SubstitutionSyntaxError(f'unterminated quote {stop} in {text!r}')
    if buf:
        parts.append(''.join(buf))
    return parts, pos


def _parse_sub(text: str, pos: int) -> tuple[Sub, int]:
    match = re.compile(r'[A-Za-z_][\w-]*').match(text, pos)
    if not match:
        raise SubstitutionSyntaxError(f'expected a substitution name after "$(" in {text!r}')
    name, pos = match.group(0), match.end()
    args: list[list[Part]] = []
    while True:
        while pos < len(text) and text[pos] in ' \t':
            pos += 1
        if pos >= len(text):
            raise SubstitutionSyntaxError(f'unterminated "$({name}" in {text!r}')
        char = text[pos]
        if char == ')':
            return Sub(name, args), pos + 1
        if char in '\'"':
            arg, pos = _parse_text(text, pos + 1, stop=char)
            args.append(arg)
            pos += 1
            continue
        arg = []
        buf: list[str] = []
        while pos < len(text) and text[pos] not in ' \t)':
            if text.startswith('$(', pos):
                if buf:
                    arg.append(''.join(buf))
                    buf = []
                sub, pos = _parse_sub(text, pos + 2)
                arg.append(sub)
                continue
            buf.append(text[pos])
            pos += 1
        if buf:
            arg.append(''.join(buf))
        args.append(arg)


#: Jazzy substitutions this interpreter evaluates; the others are known but refused with a clear line.
SUPPORTED = ('var', 'env', 'find-pkg-share', 'find-pkg-prefix', 'exec-in-pkg', 'anon', 'dirname', 'filename')


@dataclass
class Scope:
    """What substitutions read: launch configurations, environment, the current file, packages."""

    configurations: dict
    environment: dict
    file: Path
    find_prefix: Callable[[str], Path]
    anon_names: dict


def evaluate(parts: list[Part], scope: Scope) -> str:
    """The string ``parts`` stand for; raises ValueError with the reason (undefined configuration,
    unknown package, unknown or unsupported substitution, wrong argument count)."""
    return ''.join(part if isinstance(part, str) else _one(part, scope) for part in parts)


def _one(sub: Sub, scope: Scope) -> str:
    if sub.name not in schema.SUBSTITUTIONS:
        raise ValueError(f"unknown substitution '$({sub.name})' (Jazzy's: {', '.join(sorted(schema.SUBSTITUTIONS))})")
    low, high = schema.SUBSTITUTIONS[sub.name]
    if not low <= len(sub.args) <= high:
        raise ValueError(
            f"'$({sub.name})' takes {low}" + (f'-{high}' if high != low else '') + f' argument(s), got {len(sub.args)}'
        )
    if sub.name not in SUPPORTED:
        raise ValueError(
            f"substitution '$({sub.name})' is not supported by ./launch (supported: {', '.join(SUPPORTED)})"
        )
    args = [evaluate(arg, scope) for arg in sub.args]
    if sub.name == 'var':
        if args[0] in scope.configurations:
            return scope.configurations[args[0]]
        if len(args) == 2:
            return args[1]
        raise ValueError(f"launch configuration '{args[0]}' is not set (no 'arg' or 'let' defines it)")
    if sub.name == 'env':
        if args[0] in scope.environment:
            return scope.environment[args[0]]
        if len(args) == 2:
            return args[1]
        raise ValueError(f"environment variable '{args[0]}' is not set and '$(env)' has no default")
    if sub.name == 'find-pkg-share':
        return str(scope.find_prefix(args[0]) / 'share' / args[0])
    if sub.name == 'find-pkg-prefix':
        return str(scope.find_prefix(args[0]))
    if sub.name == 'exec-in-pkg':
        executable, package = args
        path = scope.find_prefix(package) / 'lib' / package / executable
        if not os.access(path, os.X_OK):
            raise ValueError(f"no executable '{executable}' in package '{package}'")
        return str(path)
    if sub.name == 'anon':
        if args[0] not in scope.anon_names:  # one unique name per base name and launch run
            host = re.sub(r'\W', '_', socket.gethostname())
            scope.anon_names[args[0]] = f'{args[0]}_{host}_{os.getpid()}_{random.randrange(1 << 63)}'
        return scope.anon_names[args[0]]
    if sub.name == 'dirname':
        return str(scope.file.parent)
    return str(scope.file)  # filename


def describe(parts: list[Part]) -> str:
    """How ``ros2 launch -s`` shows a default value: each substitution's ``describe()`` joined
    with `` + `` (``'text'``, ``LaunchConfig('x')``, ``FindPackageShare(pkg='p')``, ...)."""

    def arg(parts_of_arg: list[Part]) -> str:
        return describe(parts_of_arg)

    shown = []
    for part in parts:
        if isinstance(part, str):
            shown.append(f"'{part}'")
        elif part.name in ('var', 'env', 'anon'):
            shown.append(f"{_DESCRIBED[part.name]}({arg(part.args[0])})")
        elif part.name in ('find-pkg-share', 'find-pkg-prefix'):
            shown.append(f"{_DESCRIBED[part.name]}(pkg={arg(part.args[0])})")
        elif part.name in ('dirname', 'filename'):
            shown.append(f'{_DESCRIBED[part.name]}()')
        else:
            shown.append(f"{_DESCRIBED.get(part.name, part.name)}({', '.join(arg(a) for a in part.args)})")
    return ' + '.join(shown) if shown else "''"


_DESCRIBED = {
    'var': 'LaunchConfig',
    'env': 'EnvVar',
    'find-pkg-share': 'FindPackageShare',
    'find-pkg-prefix': 'FindPackagePrefix',
    'exec-in-pkg': 'ExecutableInPackage',
    'anon': 'AnonName',
    'dirname': 'ThisLaunchFileDir',
    'filename': 'ThisLaunchFile',
}

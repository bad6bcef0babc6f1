"""Seeded impairment of one direction of an emulated radio link (no ROS, no sockets).

Both emulators (``ardrone_emulator``, ``x80sv_emulator``) put every datagram of each direction
through an :class:`ImpairmentQueue`: the host → robot commands and the robot → host stream
(navdata, sensor packets, replies). An :class:`Impairment` says what happens to a datagram
submitted at time ``now``, decided in this order:

1. **loss** — dropped with probability ``loss`` (counted, never released);
2. **corruption** — with probability ``corrupt``, 1 to 3 of its bytes are replaced by random bytes;
3. **duplication** — with probability ``duplicate``, two copies are released;
4. **reordering** — with probability ``reorder``, held back ``reorder_delay`` s longer than the
   others, so that datagrams submitted up to ``reorder_delay`` s after it overtake it;
5. **delay** — each copy is released at ``now + delay + U(0, jitter)`` (+ the reordering hold).

Datagrams leave in order of release time, ties in submission order. A random number is drawn
only for an impairment that is switched on, so a zero probability never shifts another one's
draws: a seed gives the same losses with or without, say, jitter of 0. ``reorder`` therefore
reorders only when a later datagram arrives within the hold, and never strands a datagram.

:func:`add_impairment_arguments` gives both emulators the same command-line options (the robot →
host ones unprefixed, the host → robot ones prefixed ``--command-``);
:func:`impairments_from_args` turns them into the two :class:`Impairment` values.
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import math
import random
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

from .counters import EventCounters

MAX_DELAY = 10.0  # s, one-way delay and jitter: beyond it the link is effectively lost
MAX_REORDER_DELAY = 5.0  # s
PROBABILITIES = ('loss', 'corrupt', 'duplicate', 'reorder')
DURATIONS = {'delay': MAX_DELAY, 'jitter': MAX_DELAY, 'reorder_delay': MAX_REORDER_DELAY}


def check_impairment_value(name: str, value: float) -> float:
    """``value`` as a float if it is valid for the :class:`Impairment` field ``name``.

    Returns the float; raises ValueError (one line naming the field and its range) for a
    non-number, a NaN or infinity, a probability outside [0, 1] or a duration outside its range.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if name in PROBABILITIES:
        if not (math.isfinite(number) and 0.0 <= number <= 1.0):
            raise ValueError(f'{name} must be a probability in [0, 1], got {value}')
    elif name in DURATIONS:
        if not (math.isfinite(number) and 0.0 <= number <= DURATIONS[name]):
            raise ValueError(f'{name} must lie in [0, {DURATIONS[name]:g}] s, got {value}')
    else:
        raise ValueError(f'unknown impairment {name!r}')
    return number


@dataclass
class Impairment:
    """What happens to the datagrams of one direction (module docstring). Every field is checked
    when set, also after construction (tests change a running emulator's impairment)."""

    delay: float = 0.0  # s, constant one-way delay
    jitter: float = 0.0  # s, extra uniform delay in [0, jitter]
    loss: float = 0.0  # probability a datagram is dropped
    duplicate: float = 0.0  # probability it is released twice
    reorder: float = 0.0  # probability it is held back reorder_delay longer
    reorder_delay: float = 0.05  # s, the hold of a reordered datagram
    corrupt: float = 0.0  # probability 1-3 of its bytes are replaced

    def __setattr__(self, name: str, value: Any) -> None:
        super().__setattr__(name, check_impairment_value(name, value))

    @property
    def active(self) -> bool:
        """True when any datagram can be lost, altered, duplicated, reordered or delayed."""
        return any(getattr(self, f.name) for f in fields(self) if f.name != 'reorder_delay')

    def describe(self) -> str:
        """The impairments switched on, ``name=value`` separated by spaces (``none`` if none)."""
        parts = [
            f'{f.name}={getattr(self, f.name):g}'
            for f in fields(self)
            if f.name != 'reorder_delay' and getattr(self, f.name)
        ]
        if self.reorder:
            parts.append(f'reorder_delay={self.reorder_delay:g}')
        return ' '.join(parts) or 'none'


class ImpairmentStats(EventCounters):
    """Counts of an :class:`ImpairmentQueue`, by what happened to the datagrams: ``submitted``
    (pushed), ``lost`` (dropped, never released), ``corrupted`` (bytes replaced), ``duplicated``
    (released twice), ``reordered`` (held back reorder_delay), ``released`` (copies popped:
    submitted - lost + duplicated once all are due)."""

    NAMES = 'submitted lost corrupted duplicated reordered released'


class Release(NamedTuple):
    """A datagram leaving the queue and what it was submitted with (e.g. its destination)."""

    datagram: bytes
    meta: Any


class ImpairmentQueue:
    """One direction of the link: :meth:`push` datagrams at ``now``, :meth:`pop_due` the ones to
    deliver. The impairment is read per datagram, so changing ``impairment``'s fields applies to
    the next one. ``seed`` is an int or a string (a string seed is stable across runs)."""

    def __init__(self, impairment: Impairment | None = None, seed: int | str = 0):
        self.impairment = impairment if impairment is not None else Impairment()
        self.rng = random.Random(seed)
        self.stats = ImpairmentStats()
        self._heap: list[tuple[float, int, bytes, Any]] = []
        self._order = itertools.count()

    def _happens(self, probability: float) -> bool:
        return probability > 0.0 and self.rng.random() < probability

    def push(self, now: float, datagram: bytes, meta: Any = None) -> int:
        """Submit ``datagram`` at ``now``; returns how many copies were queued (0 when lost)."""
        imp, rng, stats = self.impairment, self.rng, self.stats
        stats.count('submitted')
        if self._happens(imp.loss):
            stats.count('lost')
            return 0
        if datagram and self._happens(imp.corrupt):
            data = bytearray(datagram)
            for _ in range(rng.randint(1, 3)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            datagram = bytes(data)
            stats.count('corrupted')
        copies = 1
        if self._happens(imp.duplicate):
            copies = 2
            stats.count('duplicated')
        hold = 0.0
        if self._happens(imp.reorder):
            hold = imp.reorder_delay
            stats.count('reordered')
        for _ in range(copies):
            release = now + imp.delay + hold + (rng.uniform(0.0, imp.jitter) if imp.jitter > 0.0 else 0.0)
            heapq.heappush(self._heap, (release, next(self._order), datagram, meta))
        return copies

    def pop_due(self, now: float) -> list[Release]:
        """The datagrams whose release time is ``<= now``, in release order."""
        out = []
        while self._heap and self._heap[0][0] <= now:
            _release, _order, datagram, meta = heapq.heappop(self._heap)
            out.append(Release(datagram, meta))
        self.stats.count('released', len(out))
        return out

    def next_release(self) -> float | None:
        """Release time of the next queued datagram (None when the queue is empty)."""
        return self._heap[0][0] if self._heap else None

    def clear(self) -> int:
        """Drop everything queued (e.g. the session it was for has ended); returns how many."""
        count = len(self._heap)
        self._heap.clear()
        return count

    def __len__(self) -> int:
        return len(self._heap)


# --------------------------------------------------------------------------- command line
def probability(text: str) -> float:
    """argparse type: a probability in [0, 1] (rejects NaN)."""
    return _argument('loss', text)


def seconds(text: str) -> float:
    """argparse type: a finite duration in [0, MAX_DELAY] s."""
    return _argument('delay', text)


def _argument(kind: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    try:
        return check_impairment_value(kind, value)
    except ValueError:
        what = 'a probability in [0, 1]' if kind in PROBABILITIES else f'a delay in [0, {MAX_DELAY:g}] s'
        raise argparse.ArgumentTypeError(f'{text} is not {what}') from None


# (field, argparse type, help of the robot -> host option)
_OPTIONS = (
    ('delay', seconds, 'one-way delay [s]'),
    ('jitter', seconds, 'extra uniform delay in [0, JITTER] s'),
    ('loss', probability, 'probability a datagram is lost'),
    ('duplicate', probability, 'probability a datagram is delivered twice'),
    ('reorder', probability, 'probability a datagram is held back --reorder-delay s (later ones overtake it)'),
    ('corrupt', probability, 'probability 1-3 bytes of a datagram are replaced'),
)
COMMAND_PREFIX = 'command_'
OPTION_NAMES = tuple(f'--{prefix}{name}' for prefix in ('', 'command-') for name, _kind, _text in _OPTIONS) + (
    '--reorder-delay',
)
"""Every option :func:`add_impairment_arguments` adds (both emulators offer exactly these)."""


def add_impairment_arguments(
    parser: argparse.ArgumentParser, stream: str, aliases: dict[str, str] | None = None
) -> None:
    """Add the impairment options, the same in both emulators, in their own argument group.

    ``--delay --jitter --loss --duplicate --reorder --corrupt`` apply to the robot → host
    datagrams (``stream`` names them in the help: "navdata", "sensor packets"), the same names
    prefixed ``--command-`` to the host → robot ones, ``--reorder-delay`` to both. ``aliases``
    maps an extra option string to a destination (``{'--rx-loss': 'command_loss'}``) for the
    names an emulator had before. Delays default to None (see :func:`impairments_from_args`).
    """
    group = parser.add_argument_group('link impairments (seeded by --seed)')
    extra: dict[str, list[str]] = {}
    for option, dest in (aliases or {}).items():
        extra.setdefault(dest, []).append(option)
    for name, kind, text in _OPTIONS:
        default = None if name == 'delay' else 0.0
        for dest, direction in ((name, f'{stream}, robot→host'), (COMMAND_PREFIX + name, 'commands, host→robot')):
            flags = ['--' + dest.replace('_', '-'), *extra.get(dest, [])]
            group.add_argument(*flags, dest=dest, type=kind, default=default, help=f'{direction}: {text}')
    group.add_argument(
        '--reorder-delay',
        type=_reorder_delay,
        default=0.05,
        help='hold of a reordered datagram, both directions [s] (default 0.05)',
    )


def _reorder_delay(text: str) -> float:
    try:
        return check_impairment_value('reorder_delay', float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text} is not a hold in [0, {MAX_REORDER_DELAY:g}] s') from None


def impairments_from_args(
    args: argparse.Namespace, command_delay: float = 0.0, delay: float = 0.0
) -> tuple[Impairment, Impairment]:
    """``(commands, stream)`` impairments from parsed :func:`add_impairment_arguments` options;
    ``command_delay`` / ``delay`` are the delays used where the option was not given (a preset)."""

    def build(prefix: str, default_delay: float) -> Impairment:
        values = {name: getattr(args, prefix + name) for name, _kind, _text in _OPTIONS}
        if values['delay'] is None:
            values['delay'] = default_delay
        return Impairment(reorder_delay=args.reorder_delay, **values)

    return build(COMMAND_PREFIX, command_delay), build('', delay)

"""Event counters with fixed names: the "dropped and counted" half of the project's bad-input rule.

A driver, emulator or node declares its counters once, as a subclass naming them::

    class ReadingCounts(EventCounters):
        NAMES = 'returns no_return too_close invalid'

(a string of names, as :func:`collections.namedtuple` takes them, or a tuple of strings)

and counts with ``counts.count('invalid')``. Reading is by attribute (``counts.invalid``) or by key
(``counts['invalid']``); :meth:`EventCounters.snapshot` gives the ``{name: count}`` dict that
diagnostics and logs print, in declaration order. A name that was not declared raises at once
(KeyError for ``count``/``[]``, AttributeError for an attribute), so a misspelt counter cannot
silently count into a new key, and a counter is never assigned: it only grows.

Tallies keyed by a value from the wire (commands by name, rejections by DID) have no fixed name
set; they stay :class:`collections.Counter`.
"""

from __future__ import annotations

from typing import ClassVar


class EventCounters:
    """A fixed set of named, non-negative event counts, all zero at first (module docstring)."""

    NAMES: ClassVar[str | tuple[str, ...]] = ()
    names: ClassVar[tuple[str, ...]] = ()  # NAMES as a tuple, in declaration order
    __slots__ = ('_counts',)
    _counts: dict[str, int]

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        names = tuple(cls.NAMES.split()) if isinstance(cls.NAMES, str) else tuple(cls.NAMES)
        bad = [n for n in names if not n.isidentifier() or n.startswith('_') or hasattr(EventCounters, n)]
        if bad or len(set(names)) != len(names):
            raise TypeError(f'{cls.__name__}.NAMES must be distinct public identifiers, got {names!r}')
        cls.names = names

    def __init__(self, **initial: int) -> None:
        """All counters at zero, or at the counts given by name (KeyError for an undeclared name)."""
        object.__setattr__(self, '_counts', dict.fromkeys(self.names, 0))
        if initial:
            for name, n in initial.items():
                self.count(name, n)

    def _unknown(self, name: str) -> str:
        return f'{type(self).__name__} has no counter {name!r} (declared: {", ".join(self.names)})'

    def count(self, name: str, n: int = 1) -> int:
        """Add ``n`` (default 1) events to counter ``name``; returns its new count.

        Raises KeyError for an undeclared name and ValueError for a negative or non-integer ``n``.
        """
        counts = self._counts
        if name not in counts:
            raise KeyError(self._unknown(name))
        if type(n) is not int or n < 0:  # not a bool, a float or an int subclass either
            raise ValueError(f'{type(self).__name__}.{name}: a count grows by a whole number >= 0, got {n!r}')
        counts[name] += n
        return counts[name]

    def add(self, other: EventCounters) -> None:
        """Add every count of ``other`` (KeyError when it has a counter this one does not declare)."""
        for name, n in other.snapshot().items():
            self.count(name, n)

    def snapshot(self) -> dict[str, int]:
        """A copy of the counts, ``{name: count}`` in declaration order."""
        return dict(self._counts)

    def __getitem__(self, name: str) -> int:
        """The count of ``name``; KeyError for an undeclared name."""
        try:
            return self._counts[name]
        except KeyError:
            raise KeyError(self._unknown(name)) from None

    def __getattr__(self, name: str) -> int:
        # only called when normal lookup fails, i.e. for the counter names
        if not name.startswith('_'):
            counts = self._counts
            if name in counts:
                return counts[name]
            raise AttributeError(self._unknown(name))
        raise AttributeError(name)

    def __setattr__(self, name: str, value: object) -> None:
        if name in self.names:
            raise AttributeError(f'{type(self).__name__}.{name} is a counter: use count({name!r})')
        object.__setattr__(self, name, value)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EventCounters):
            return NotImplemented
        return type(self) is type(other) and self._counts == other._counts

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __repr__(self) -> str:
        return f'{type(self).__name__}({", ".join(f"{k}={v}" for k, v in self._counts.items())})'

"""Which topics ``record`` takes: all, a list, a regex, minus an exclude regex (like ros2 bag)."""

from __future__ import annotations

import re

from .errors import BagError


def absolute(topic: str) -> str:
    """A topic given on the command line, as the graph names it (relative names at the root)."""
    topic = topic.strip()
    return topic if topic.startswith('/') else '/' + topic


def is_hidden(topic: str) -> bool:
    return any(token.startswith('_') for token in topic.split('/') if token)


class TopicSelection:
    """``record -a`` / ``--topics`` / ``--regex`` / ``--exclude`` as one predicate."""

    def __init__(self, topics=(), regex: str = '', exclude: str = '', all_topics: bool = False,
                 include_hidden: bool = False):
        self.topics = {absolute(t) for t in topics}
        try:
            self.regex = re.compile(regex) if regex else None
            self.exclude = re.compile(exclude) if exclude else None
        except re.error as exc:
            raise BagError(f'invalid topic regex: {exc}') from None
        self.all_topics = all_topics or (not self.topics and self.regex is None)
        self.include_hidden = include_hidden

    def matches(self, topic: str) -> bool:
        if self.exclude is not None and self.exclude.search(topic):
            return False
        if topic in self.topics:
            return True
        if not self.include_hidden and is_hidden(topic):
            return False
        if self.all_topics:
            return True
        return self.regex is not None and self.regex.search(topic) is not None


def parse_remaps(remaps) -> dict[str, str]:
    """``--remap OLD:=NEW`` pairs as a dict of absolute topic names."""
    result = {}
    for item in remaps or ():
        old, sep, new = item.partition(':=')
        if not sep or not old.strip() or not new.strip():
            raise BagError(f'invalid remap {item!r} (expected OLD:=NEW)')
        result[absolute(old)] = absolute(new)
    return result

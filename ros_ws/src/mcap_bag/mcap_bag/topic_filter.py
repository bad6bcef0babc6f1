"""Which topics ``record`` takes and ``play`` replays, with ``ros2 bag``'s (Jazzy) filter rules.

Recording: ``--all``/``--all-topics`` take every (non-hidden) topic and override ``--topics``
and ``--regex``; otherwise a topic is taken if it is listed (``--topics`` or positional), matches
``--regex`` or has one of the ``--topic-types``. ``--exclude-regex``, ``--exclude-topics`` and
``--exclude-topic-types`` apply on top of all of these. With no selection at all this recorder
takes every topic (``ros2 bag`` would refuse to start).
"""

from __future__ import annotations

import re
from typing import Iterable

from .errors import BagError


def absolute(topic: str) -> str:
    """A topic given on the command line, as the graph names it (relative names at the root)."""
    topic = topic.strip()
    return topic if topic.startswith('/') else '/' + topic


def is_hidden(topic: str) -> bool:
    return any(token.startswith('_') for token in topic.split('/') if token)


def _compile(pattern: str, option: str):
    try:
        return re.compile(pattern) if pattern else None
    except re.error as exc:
        raise BagError(f'invalid topic regex for {option} {pattern!r}: {exc}') from None


class TopicSelection:
    """The topic options of ``record`` (or ``play``) as one predicate, :meth:`matches`.

    Raises BagError for an invalid regex.
    """

    def __init__(
        self,
        topics: Iterable[str] = (),
        regex: str = '',
        exclude: str = '',
        all_topics: bool = False,
        include_hidden: bool = False,
        exclude_topics: Iterable[str] = (),
        topic_types: Iterable[str] = (),
        exclude_topic_types: Iterable[str] = (),
    ):
        self.topics = {absolute(t) for t in topics}
        self.regex = _compile(regex, '--regex')
        self.exclude = _compile(exclude, '--exclude-regex')
        self.exclude_topics = {absolute(t) for t in exclude_topics}
        self.topic_types = set(topic_types)
        self.exclude_topic_types = set(exclude_topic_types)
        self.all_topics = all_topics or (not self.topics and self.regex is None and not self.topic_types)
        self.include_hidden = include_hidden

    def matches(self, topic: str, type_name: str | None = None) -> bool:
        """Whether ``topic`` (of ``type_name``, if known) is selected."""
        if self.exclude is not None and self.exclude.search(topic):
            return False
        if topic in self.exclude_topics:
            return False
        if type_name is not None and type_name in self.exclude_topic_types:
            return False
        if topic in self.topics:
            return True
        if not self.include_hidden and is_hidden(topic):
            return False
        if self.all_topics:
            return True
        if type_name is not None and type_name in self.topic_types:
            return True
        return self.regex is not None and self.regex.search(topic) is not None


def playback_topics(
    bag_topics: dict[str, str],
    topics: Iterable[str] | None = None,
    regex: str = '',
    exclude_regex: str = '',
    exclude_topics: Iterable[str] = (),
) -> list[str]:
    """The bag's topics that ``play`` replays, in the bag's order.

    ``bag_topics`` maps topic name to type. As ``ros2 bag play`` filters: with ``--topics`` and/or
    ``--regex`` a topic is played if it is listed or matches; without either every topic is;
    ``--exclude-regex`` and ``--exclude-topics`` then remove topics. Hidden topics recorded in the
    bag are played like any other. Raises BagError for an invalid regex.
    """
    listed = None if topics is None else {absolute(t) for t in topics}
    wanted = _compile(regex, '--regex')
    unwanted = _compile(exclude_regex, '--exclude-regex')
    excluded = {absolute(t) for t in exclude_topics}
    result = []
    for name in bag_topics:
        if listed is not None or wanted is not None:
            if not ((listed is not None and name in listed) or (wanted is not None and wanted.search(name))):
                continue
        if name in excluded or (unwanted is not None and unwanted.search(name)):
            continue
        result.append(name)
    return result


def parse_remaps(remaps) -> dict[str, str]:
    """``--remap OLD:=NEW`` pairs as a dict of absolute topic names."""
    result = {}
    for item in remaps or ():
        old, sep, new = item.partition(':=')
        if not sep or not old.strip() or not new.strip():
            raise BagError(f'invalid remap {item!r} (expected OLD:=NEW)')
        result[absolute(old)] = absolute(new)
    return result

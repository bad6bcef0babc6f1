"""Fixtures of mcap_bag's graph tests: the ``play`` and ``record`` executables started in the
launch harness with their options written as on a command line."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Callable

import pytest

from ros_harness import Launcher, Process


def _verb(launcher: Launcher, verb: str, bag_args: list[str], options: str, extra: tuple, kwargs: dict) -> Process:
    kwargs.setdefault('label', verb)
    return launcher.run('mcap_bag', verb, *bag_args, *shlex.split(options), *extra, **kwargs)


@pytest.fixture
def play_bag(launcher: Launcher) -> Callable[..., Process]:
    """``play_bag(bag, options='', *extra, **run)``: ``play BAG OPTIONS EXTRA`` (``options`` split as
    a shell would, e.g. ``'--rate 2 --clock --wait-for-subscribers 10'``; ``extra`` arguments, such
    as paths, appended verbatim); ``run`` goes to :meth:`Launcher.run` (label ``play`` unless
    given). Returns the started process."""

    def play(bag: Path | str, options: str = '', *extra: str, **run) -> Process:
        return _verb(launcher, 'play', [str(bag)], options, extra, run)

    return play


@pytest.fixture
def record_bag(launcher: Launcher) -> Callable[..., Process]:
    """``record_bag(bag, options='', *extra, **run)``: ``record -o BAG OPTIONS EXTRA``, as :func:`play_bag`."""

    def record(bag: Path | str, options: str = '', *extra: str, **run) -> Process:
        return _verb(launcher, 'record', ['-o', str(bag)], options, extra, run)

    return record

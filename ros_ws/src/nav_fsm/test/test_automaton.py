"""The hybrid automaton of Figure 3.12: guards, the follow-wall direction, and the Zeno guard."""

import itertools

import numpy as np
import pytest

from nav_fsm.automaton import TRANSITIONS, Events, Mode, NavigationAutomaton


def at(mode, t=0.0, min_dwell=0.3):
    automaton = NavigationAutomaton(min_dwell)
    automaton.force(mode, t)
    return automaton


def test_go_to_goal_to_follow_wall_picks_the_direction_3_28_3_29():
    for prefer_ccw, target in ((True, Mode.FOLLOW_WALL_CCW), (False, Mode.FOLLOW_WALL_CW)):
        automaton = at(Mode.GO_TO_GOAL)
        assert automaton.step(1.0, Events(at_obstacle=True, clear_shot=False, prefer_ccw=prefer_ccw))
        assert automaton.mode == target
    # an obstacle beside the way (clear shot) does not start follow-wall
    automaton = at(Mode.GO_TO_GOAL)
    assert not automaton.step(1.0, Events(at_obstacle=True, clear_shot=True))


def test_follow_wall_ends_only_with_progress_and_clear_shot_3_30_3_32():
    for progress, clear, expected in (
        (True, True, Mode.GO_TO_GOAL),
        (True, False, Mode.FOLLOW_WALL_CW),
        (False, True, Mode.FOLLOW_WALL_CW),
    ):
        automaton = at(Mode.FOLLOW_WALL_CW)
        automaton.step(1.0, Events(at_obstacle=True, progress=progress, clear_shot=clear))
        assert automaton.mode == expected


def test_safety_and_arrival_switches_ignore_the_dwell_time():
    automaton = at(Mode.GO_TO_GOAL, t=0.0, min_dwell=1.0)
    assert automaton.step(0.01, Events(unsafe=True, safe=False))
    assert automaton.mode == Mode.AVOID_OBSTACLE
    assert not automaton.step(0.5, Events(safe=True, clear_shot=True))  # dwell not over
    assert automaton.step(1.01, Events(safe=True, clear_shot=True))
    assert automaton.mode == Mode.GO_TO_GOAL
    assert automaton.step(1.02, Events(at_goal_position=True))
    assert automaton.step(1.03, Events(at_goal_position=True, heading_aligned=True))
    assert automaton.mode == Mode.AT_GOAL
    assert not automaton.step(1.5, Events(left_goal=True))  # guarded by dwell
    assert automaton.step(2.1, Events(left_goal=True)) and automaton.mode == Mode.GO_TO_GOAL


def test_no_zeno_switching_under_chattering_guards():
    """Guards flipping every 1 ms for 10 s: the dwell guard bounds the switch count.

    Without dwell-free cycles in the transition graph (checked below), every cycle takes at least
    min_dwell, so at most (number of modes) switches happen per min_dwell.
    """
    rng = np.random.default_rng(1)
    names = [f for f in Events.__dataclass_fields__]
    automaton = at(Mode.GO_TO_GOAL, min_dwell=0.3)
    times = np.arange(1, 10001) * 1e-3
    for t in times:
        automaton.step(t, Events(**{n: bool(rng.integers(2)) for n in names}))
    assert automaton.switches > 10  # it does switch
    assert automaton.switches <= len(Mode) * (10.0 / 0.3 + 1)
    # the undwelled transitions form no cycle
    edges = {(s, row.target) for row in TRANSITIONS if not row.dwell for s in row.sources}
    reach = {m: {t for s, t in edges if s == m} for m in Mode}
    for _ in Mode:
        for m in Mode:
            reach[m] |= set(itertools.chain.from_iterable(reach[n] for n in reach[m]))
    assert all(m not in reach[m] for m in Mode)


def test_loop_closure_reverses_the_sliding_direction():
    automaton = at(Mode.FOLLOW_WALL_CW)
    assert automaton.step(1.0, Events(loop_closed=True, at_obstacle=True, clear_shot=False))
    assert automaton.mode == Mode.FOLLOW_WALL_CCW


def test_bad_dwell_is_rejected():
    with pytest.raises(ValueError):
        NavigationAutomaton(min_dwell=-1.0)

"""The navigation supervisor as an explicit hybrid automaton (§3.1.2.2.5, Figure 3.12).

Discrete states are the modes; each transition is a (source modes, guard, target) row of
:data:`TRANSITIONS`, tried in order. Guards read an :class:`Events` record computed by the
navigator from the continuous state. Zeno switching (infinitely many switches in finite time, the
hazard of hard switches named in §3.1.2.2.3) is excluded by a dwell time: a transition marked
``dwell`` may fire only after ``min_dwell`` seconds in the current mode. Only the safety switch
into avoid-obstacle and the arrival transitions are exempt, and avoid-obstacle itself can only be
left by a dwell-guarded transition, so between two switches into any mode at least ``min_dwell``
passes.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Callable


class Mode(str, Enum):
    IDLE = 'idle'  # no goal
    GO_TO_GOAL = 'go_to_goal'
    AVOID_OBSTACLE = 'avoid_obstacle'  # blended AO + GTG (3.23)
    FOLLOW_WALL_CW = 'follow_wall_cw'
    FOLLOW_WALL_CCW = 'follow_wall_ccw'
    ALIGN_HEADING = 'align_heading'  # at the goal position, final turn to the goal heading
    AT_GOAL = 'at_goal'
    STOPPED = 'stopped'  # data timeout or fault (set by the node, not by a guard)
    UNREACHABLE = 'unreachable'  # diagnosed by the navigator; only a new goal leaves it

    def __str__(self):
        return self.value


MOVING = frozenset({Mode.GO_TO_GOAL, Mode.AVOID_OBSTACLE, Mode.FOLLOW_WALL_CW, Mode.FOLLOW_WALL_CCW})
FOLLOW_WALL = frozenset({Mode.FOLLOW_WALL_CW, Mode.FOLLOW_WALL_CCW})


@dataclass(frozen=True)
class Events:
    """The guard predicates at one instant."""

    at_goal_position: bool = False  # ‖x − x_g‖ < position tolerance
    left_goal: bool = False  # ‖x − x_g‖ > 2 × position tolerance (hysteresis)
    heading_aligned: bool = False  # |φ_g − φ| < heading tolerance
    unsafe: bool = False  # clearance < unsafe distance
    safe: bool = True  # clearance > unsafe distance + hysteresis
    at_obstacle: bool = False  # clearance < follow-wall distance
    clear_shot: bool = True  # (3.32), true when no obstacle is seen
    progress: bool = False  # (3.30)–(3.31)
    prefer_ccw: bool = False  # (3.28) (else (3.29))
    wall_lost: bool = False  # follow-wall: no boundary in sight for wall_lost_time
    loop_closed: bool = False  # follow-wall: back where it started sliding, without progress


@dataclass(frozen=True)
class Transition:
    sources: frozenset
    guard: Callable[[Events], bool]
    target: Mode
    dwell: bool
    name: str


def _follow_wall_rows(sources, guard, name):
    return [
        Transition(sources, lambda e: guard(e) and e.prefer_ccw, Mode.FOLLOW_WALL_CCW, True, name + ' (3.28)'),
        Transition(sources, lambda e: guard(e) and not e.prefer_ccw, Mode.FOLLOW_WALL_CW, True, name + ' (3.29)'),
    ]


TRANSITIONS: tuple[Transition, ...] = tuple(
    [
        Transition(MOVING, lambda e: e.at_goal_position, Mode.ALIGN_HEADING, False, 'goal position reached'),
        Transition(
            frozenset({Mode.ALIGN_HEADING}), lambda e: e.heading_aligned, Mode.AT_GOAL, False, 'goal heading reached'
        ),
        Transition(
            frozenset({Mode.ALIGN_HEADING, Mode.AT_GOAL}),
            lambda e: e.left_goal,
            Mode.GO_TO_GOAL,
            True,
            'pushed off the goal',
        ),
        Transition(
            frozenset({Mode.GO_TO_GOAL}) | FOLLOW_WALL, lambda e: e.unsafe, Mode.AVOID_OBSTACLE, False, 'unsafe'
        ),
        Transition(
            frozenset({Mode.AVOID_OBSTACLE}),
            lambda e: e.safe and e.clear_shot,
            Mode.GO_TO_GOAL,
            True,
            'safe, clear shot',
        ),
        *_follow_wall_rows(
            frozenset({Mode.AVOID_OBSTACLE}), lambda e: e.safe and not e.clear_shot, 'safe, obstacle in the way'
        ),
        *_follow_wall_rows(frozenset({Mode.GO_TO_GOAL}), lambda e: e.at_obstacle and not e.clear_shot, 'at obstacle'),
        Transition(
            FOLLOW_WALL,
            lambda e: e.progress and e.clear_shot,
            Mode.GO_TO_GOAL,
            True,
            'enough progress and clear shot (3.30)-(3.32)',
        ),
        Transition(FOLLOW_WALL, lambda e: e.wall_lost, Mode.GO_TO_GOAL, True, 'boundary lost'),
        # a full loop round a boundary without progress: the goal is not on this side, slide the other way
        Transition(
            frozenset({Mode.FOLLOW_WALL_CW}), lambda e: e.loop_closed, Mode.FOLLOW_WALL_CCW, True, 'loop closed'
        ),
        Transition(
            frozenset({Mode.FOLLOW_WALL_CCW}), lambda e: e.loop_closed, Mode.FOLLOW_WALL_CW, True, 'loop closed'
        ),
    ]
)


class NavigationAutomaton:
    """Current mode, time of the last switch and switch statistics."""

    def __init__(self, min_dwell: float = 0.3, transitions=TRANSITIONS):
        if not min_dwell >= 0:
            raise ValueError(f'min_dwell must be >= 0, got {min_dwell}')
        self.min_dwell = float(min_dwell)
        self.transitions = transitions
        self.mode = Mode.IDLE
        self.switch_time = 0.0
        self.switches = 0
        self.last_transition = ''

    def force(self, mode: Mode, t: float, reason: str = 'forced'):
        """Enter ``mode`` unconditionally (new goal, goal cancelled, data timeout)."""
        if mode != self.mode:
            self.mode = mode
            self.switch_time = float(t)
            self.switches += 1
            self.last_transition = reason

    def step(self, t: float, events: Events) -> bool:
        """Fire the first enabled transition (at most one per step); True if the mode changed."""
        dwelt = t - self.switch_time >= self.min_dwell
        for row in self.transitions:
            if self.mode in row.sources and (dwelt or not row.dwell) and row.guard(events):
                self.mode = row.target
                self.switch_time = float(t)
                self.switches += 1
                self.last_transition = row.name
                return True
        return False

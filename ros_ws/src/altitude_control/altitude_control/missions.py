"""Waypoint missions: a list of (altitude, dwell) pairs flown one after the other (§5.6.1).

The dissertation's mission (§5.6.1, Figures 7.38–7.40): 1 m, 2 m, back to 1 m with a 5 s wait
at each, then 1.5 m for 10–15 s (12.5 s here), then land — :data:`DISSERTATION_MISSION`.

A waypoint is *reached* when the altitude is within ``tolerance`` of it; its dwell time counts
from then. A waypoint not reached within ``approach_timeout`` fails the mission (the setpoint
then stays where it is and the failure is reported). The mission assumes the drone is already
flying (the node does not take off); with ``land_at_end`` the runner's final state asks the
node to land.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

DISSERTATION_MISSION = ((1.0, 5.0), (2.0, 5.0), (1.0, 5.0), (1.5, 12.5))

IDLE, APPROACHING, DWELLING, LANDING, DONE, FAILED = 'idle', 'approaching', 'dwelling', 'landing', 'done', 'failed'
#: Why a mission failed (:attr:`MissionRunner.failure`): a waypoint not reached in time, or stopped.
TIMEOUT, ABORTED = 'timeout', 'aborted'


@dataclass(frozen=True)
class Waypoint:
    altitude: float
    dwell: float


def parse_mission(flat, max_altitude: float = 10.0) -> tuple[Waypoint, ...]:
    """[alt0, dwell0, alt1, dwell1, ...] (a ROS double-array parameter) or [(alt, dwell), ...]."""
    values = list(flat)
    if values and isinstance(values[0], (tuple, list)):
        values = [float(v) for pair in values for v in pair]
    if len(values) % 2:
        raise ValueError('a mission is a flat list of (altitude, dwell) pairs: even length required')
    waypoints = []
    for i in range(0, len(values), 2):
        alt, dwell = float(values[i]), float(values[i + 1])
        if not (math.isfinite(alt) and 0.0 < alt <= max_altitude):
            raise ValueError(f'waypoint {i // 2}: altitude {alt} m outside (0, {max_altitude}]')
        if not (math.isfinite(dwell) and dwell >= 0.0):
            raise ValueError(f'waypoint {i // 2}: dwell {dwell} s must be >= 0')
        waypoints.append(Waypoint(alt, dwell))
    return tuple(waypoints)


def flatten_mission(waypoints) -> list[float]:
    """[alt0, dwell0, alt1, dwell1, ...] of ``waypoints`` (the ``mission`` parameter's form)."""
    return [float(v) for w in waypoints for v in (w.altitude, w.dwell)]


def mission_from_goal(altitudes, dwell_times, max_altitude: float = 10.0) -> tuple[Waypoint, ...]:
    """The waypoints of an ``AltitudeMission`` goal: one altitude [m] and one dwell time [s] each
    (``dwell_times`` empty = no dwell). Returns the waypoints; raises ValueError with the reason
    for an empty goal, mismatched lists or a non-finite / out-of-range value."""
    altitudes, dwell_times = [float(a) for a in altitudes], [float(d) for d in dwell_times]
    if not altitudes:
        raise ValueError('the goal has no waypoint')
    if dwell_times and len(dwell_times) != len(altitudes):
        raise ValueError(
            f'{len(altitudes)} altitudes but {len(dwell_times)} dwell times (give one per altitude, or none)'
        )
    dwell_times = dwell_times or [0.0] * len(altitudes)
    return parse_mission([v for pair in zip(altitudes, dwell_times) for v in pair], max_altitude)


class MissionRunner:
    """State machine producing the altitude setpoint of a waypoint mission."""

    def __init__(self, waypoints, tolerance: float = 0.1, approach_timeout: float = 30.0, land_at_end: bool = True):
        self.waypoints = tuple(w if isinstance(w, Waypoint) else Waypoint(*map(float, w)) for w in waypoints)
        if not self.waypoints:
            raise ValueError('a mission needs at least one waypoint')
        if not tolerance > 0:
            raise ValueError('tolerance must be positive')
        if not approach_timeout > 0:
            raise ValueError('approach_timeout must be positive')
        self.tolerance = float(tolerance)
        self.approach_timeout = float(approach_timeout)
        self.land_at_end = bool(land_at_end)
        self.state = IDLE
        self.index = -1
        self._phase_start = 0.0
        self.message = ''
        self.failure: str | None = None  # TIMEOUT or ABORTED once FAILED
        self.reached = 0  # waypoints reached (dwell started)

    @property
    def active(self) -> bool:
        return self.state in (APPROACHING, DWELLING)

    @property
    def setpoint(self) -> float | None:
        if 0 <= self.index < len(self.waypoints) and self.state in (APPROACHING, DWELLING, FAILED):
            return self.waypoints[self.index].altitude
        return None

    def start(self, t: float) -> None:
        self.index = 0
        self.state = APPROACHING
        self._phase_start = t
        self.message = f'waypoint 1/{len(self.waypoints)}: going to {self.waypoints[0].altitude:.2f} m'

    def abort(self, reason: str = 'aborted') -> None:
        if self.active:
            self.state = FAILED
            self.failure = ABORTED
            self.message = reason

    def update(self, t: float, altitude: float) -> float | None:
        """Advance with the current altitude; returns the setpoint to fly (None when not running)."""
        if not self.active:
            return self.setpoint
        wp = self.waypoints[self.index]
        if self.state == APPROACHING:
            if math.isfinite(altitude) and abs(altitude - wp.altitude) <= self.tolerance:
                self.state, self._phase_start = DWELLING, t
                self.reached += 1
                self.message = (
                    f'waypoint {self.index + 1}/{len(self.waypoints)}: at {wp.altitude:.2f} m, dwell {wp.dwell:g} s'
                )
            elif t - self._phase_start > self.approach_timeout:
                self.state = FAILED
                self.failure = TIMEOUT
                self.message = (
                    f'waypoint {self.index + 1}/{len(self.waypoints)} ({wp.altitude:.2f} m) '
                    f'not reached within {self.approach_timeout:g} s'
                )
                return self.setpoint
        if self.state == DWELLING and t - self._phase_start >= wp.dwell:
            self.index += 1
            if self.index >= len(self.waypoints):
                self.state = LANDING if self.land_at_end else DONE
                self.message = 'mission complete' + (': landing' if self.land_at_end else '')
                return None
            self.state, self._phase_start = APPROACHING, t
            nxt = self.waypoints[self.index]
            self.message = f'waypoint {self.index + 1}/{len(self.waypoints)}: going to {nxt.altitude:.2f} m'
        return self.setpoint

    @property
    def finished(self) -> bool:
        """True once the mission is over: complete (landing or done) or failed."""
        return self.state in (LANDING, DONE, FAILED)

    def finish_landing(self) -> None:
        """The node calls this once it has sent the land command."""
        if self.state == LANDING:
            self.state = DONE

    def progress(self) -> dict:
        """State, 1-based waypoint number (the last one once the mission is complete: never n+1 of n),
        waypoint count, setpoint and message."""
        return {
            'state': self.state,
            'waypoint': min(self.index + 1, len(self.waypoints)),
            'waypoints': len(self.waypoints),
            'setpoint': self.setpoint,
            'message': self.message,
        }

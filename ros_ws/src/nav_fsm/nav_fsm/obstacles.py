"""Range readings → obstacle points in the world frame (§4.2.2: "seven IR and three ultrasonic range
sensors for collision detection").

A reading r of the sensor mounted at (x_s, y_s, ψ_s) in ``base_link`` is the point
(x_s + r cos ψ_s, y_s + r sin ψ_s) in ``base_link``, carried into the world frame by the odometry
pose (x, y, φ). REP 117 values: ``+inf`` (no return) gives no point; ``-inf`` (closer than
``min_range``) gives a point at ``min_range`` — the obstacle is at least that close, the
conservative choice; ``nan`` and finite values outside [min_range, max_range] are invalid, dropped
and counted. A cone sensor (the 30° sonars) reports the nearest echo anywhere in its cone; the point
is put on the axis, and only echoes within ``sonar_trust_range`` are used (beyond, the axis point
may be far from the echo and would draw phantom walls across open gaps).

:class:`ObstacleMemory` keeps the points of the last ``memory_time`` seconds, so that a wall corner
stays known after the robot has driven past the sensor that saw it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from robot_common.counters import EventCounters


class ReadingCounts(EventCounters):
    """Per-update and cumulative counts of reading kinds (for nav_fsm/status)."""

    NAMES = 'returns no_return too_close invalid'


class RangeGeometry:
    """The mounting poses and range limits of a robot's range sensors (from RobotConfig.sensors)."""

    def __init__(self, specs, sonar_trust_range: float = math.inf):
        self.specs = tuple(specs)
        self.frame_ids = [s.frame_id for s in self.specs]
        self.index = {frame: i for i, frame in enumerate(self.frame_ids)}
        self.x = np.array([s.x for s in self.specs], dtype=float)
        self.y = np.array([s.y for s in self.specs], dtype=float)
        self.cos = np.cos([s.yaw for s in self.specs])
        self.sin = np.sin([s.yaw for s in self.specs])
        self.min_range = np.array([s.min_range for s in self.specs], dtype=float)
        self.max_range = np.array([s.max_range for s in self.specs], dtype=float)
        # a wide cone's echo can come from anywhere across it: at range r the point on the axis
        # may be r·tan(fov/2) off, so far sonar echoes are not turned into points
        self.trust_range = np.array(
            [sonar_trust_range if s.radiation_type == 'ultrasound' else math.inf for s in self.specs], dtype=float
        )
        # plain-float copies for the per-reading loop
        self._x, self._y = self.x.tolist(), self.y.tolist()
        self._cos, self._sin = self.cos.tolist(), self.sin.tolist()
        self._min, self._max = self.min_range.tolist(), self.max_range.tolist()
        self._trust = self.trust_range.tolist()

    def _classify(self, readings):
        """(sensor index, distance along the axis) of each usable reading, and the counts.

        Ten sensors: a plain loop is several times faster than numpy's per-call overhead here.
        """
        values = readings if isinstance(readings, dict) else None
        if values is None:
            array = np.asarray(readings, dtype=float)
            if array.shape != (len(self.specs),):
                raise ValueError(f'expected {len(self.specs)} readings, got shape {array.shape}')
            sequence = array.tolist()
        else:
            sequence = [values.get(frame, math.nan) for frame in self.frame_ids]
        used = []
        returns = no_return = too_close = invalid = 0  # plain ints in the loop, one ReadingCounts at the end
        for i, r in enumerate(sequence):
            r = float(r)
            if r == math.inf:
                no_return += 1
            elif r == -math.inf:
                too_close += 1
                used.append((i, self._min[i]))
            elif self._min[i] <= r <= self._max[i]:  # False for NaN
                returns += 1
                if r <= self._trust[i]:
                    used.append((i, r))
            else:
                invalid += 1
        return used, ReadingCounts(returns=returns, no_return=no_return, too_close=too_close, invalid=invalid)

    def body_points(self, readings):
        """Obstacle points in ``base_link`` (M, 2), the sensor index of each, and the counts."""
        used, counts = self._classify(readings)
        points = np.array(
            [(self._x[i] + d * self._cos[i], self._y[i] + d * self._sin[i]) for i, d in used], dtype=float
        ).reshape(-1, 2)
        return points, np.array([i for i, _ in used], dtype=int), counts

    def world_points(self, pose, readings):
        """Obstacle points in the world frame for the robot at ``pose`` = (x, y, φ)."""
        used, counts = self._classify(readings)
        x, y, phi = (float(v) for v in pose)
        c, s = math.cos(phi), math.sin(phi)
        rows = []
        for i, d in used:
            bx = self._x[i] + d * self._cos[i]
            by = self._y[i] + d * self._sin[i]
            rows.append((x + c * bx - s * by, y + s * bx + c * by))
        return np.array(rows, dtype=float).reshape(-1, 2), np.array([i for i, _ in used], dtype=int), counts


@dataclass
class ObstacleMemory:
    """World-frame obstacle points of the last ``memory_time`` seconds (at most ``capacity``)."""

    geometry: RangeGeometry
    memory_time: float = 1.0
    capacity: int = 400
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    stamps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    totals: ReadingCounts = field(default_factory=ReadingCounts)

    def clear(self):
        self.points = np.zeros((0, 2))
        self.stamps = np.zeros(0)

    def update(self, t: float, pose, readings) -> ReadingCounts:
        """Add the points of one set of readings taken at time ``t`` from ``pose``; forget old ones."""
        new, _, counts = self.geometry.world_points(pose, readings)
        self.totals.add(counts)
        if self.memory_time <= 0:
            self.points, self.stamps = new, np.full(len(new), float(t))
            return counts
        first = int(np.searchsorted(self.stamps, t - self.memory_time, side='right'))  # stamps ascend
        self.points = np.concatenate((self.points[first:], new))[-self.capacity :]
        self.stamps = np.concatenate((self.stamps[first:], np.full(len(new), float(t))))[-self.capacity :]
        return counts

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


@dataclass
class ReadingCounts:
    """Per-update and cumulative counts of reading kinds (for nav_fsm/status)."""

    returns: int = 0
    no_return: int = 0
    too_close: int = 0
    invalid: int = 0

    def add(self, other: 'ReadingCounts'):
        self.returns += other.returns
        self.no_return += other.no_return
        self.too_close += other.too_close
        self.invalid += other.invalid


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
        self.trust_range = np.array([sonar_trust_range if s.radiation_type == 'ultrasound' else math.inf
                                     for s in self.specs], dtype=float)

    def as_array(self, readings) -> np.ndarray:
        """Readings as an array in spec order; a mapping frame_id → range may omit sensors (NaN)."""
        if isinstance(readings, dict):
            values = np.full(len(self.specs), np.nan)
            for frame, value in readings.items():
                i = self.index.get(frame)
                if i is not None:
                    values[i] = value
            return values
        values = np.asarray(readings, dtype=float)
        if values.shape != (len(self.specs),):
            raise ValueError(f'expected {len(self.specs)} readings, got shape {values.shape}')
        return values

    def body_points(self, readings):
        """Obstacle points in ``base_link`` (M, 2), the sensor index of each, and the counts."""
        r = self.as_array(readings)
        no_return = r == np.inf
        too_close = r == -np.inf
        finite = np.isfinite(r)
        in_range = finite & (r >= self.min_range) & (r <= self.max_range)
        invalid = ~(no_return | too_close | in_range)
        use = (in_range & (r <= self.trust_range)) | too_close
        distance = np.where(too_close, self.min_range, r)[use]
        index = np.flatnonzero(use)
        points = np.column_stack((self.x[index] + distance * self.cos[index],
                                  self.y[index] + distance * self.sin[index]))
        counts = ReadingCounts(returns=int(in_range.sum()), no_return=int(no_return.sum()),
                               too_close=int(too_close.sum()), invalid=int(invalid.sum()))
        return points, index, counts

    def world_points(self, pose, readings):
        """Obstacle points in the world frame for the robot at ``pose`` = (x, y, φ)."""
        points, index, counts = self.body_points(readings)
        x, y, phi = (float(v) for v in pose)
        c, s = math.cos(phi), math.sin(phi)
        world = np.column_stack((x + c * points[:, 0] - s * points[:, 1],
                                 y + s * points[:, 0] + c * points[:, 1]))
        return world, index, counts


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
        keep = self.stamps > t - self.memory_time if self.memory_time > 0 else np.zeros(len(self.stamps), bool)
        self.points = np.concatenate((self.points[keep], new))[-self.capacity:]
        self.stamps = np.concatenate((self.stamps[keep], np.full(len(new), float(t))))[-self.capacity:]
        return counts

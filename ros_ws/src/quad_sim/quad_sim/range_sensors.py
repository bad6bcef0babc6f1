"""The X80SV's IR and sonar rangers by ray casting (REP 117 special values).

Each sensor casts a fan of rays across its field of view and reports the nearest hit, as a
cone-shaped sonar or IR beam returns the first echo. All rays of all sensors are cast in one
vectorised call (rays × world segments). Readings:

* ``+inf`` — no return within ``max_range``;
* ``-inf`` — a return nearer than ``min_range`` (also when the sensor is inside an obstacle or
  beyond the outer walls, i.e. pressed against or through a surface);
* ``nan`` — invalid (a non-finite pose);
* otherwise the distance [m], with Gaussian noise of the sensor's ``noise_std`` if an ``rng`` is given.
"""

from __future__ import annotations

import math

import numpy as np

from robot_common.robot_config import RangeSensorSpec
from .world import World

RAY_SPACING = math.radians(3.0)


def rays_for(field_of_view: float, spacing: float = RAY_SPACING) -> int:
    """Number of rays across a field of view: both edges and the boresight, at most about ``spacing``
    apart (an odd count; 1 if fov = 0)."""
    if field_of_view <= 0.0:
        return 1
    n = int(math.ceil(field_of_view / spacing - 1e-3)) + 1
    return n if n % 2 else n + 1


class RangeSensorArray:
    """All range sensors of a robot against one world."""

    def __init__(self, specs, world: World, rng: np.random.Generator | None = None, ray_spacing: float = RAY_SPACING):
        self.specs: tuple[RangeSensorSpec, ...] = tuple(specs)
        self.world = world
        self.rng = rng
        ray_x: list[float] = []
        ray_y: list[float] = []
        ray_yaw: list[float] = []
        ray_max: list[float] = []
        starts: list[int] = []
        for spec in self.specs:
            n = rays_for(spec.field_of_view, ray_spacing)
            offsets = np.linspace(-spec.field_of_view / 2, spec.field_of_view / 2, n) if n > 1 else np.zeros(1)
            starts.append(len(ray_x))
            ray_x += [spec.x] * n
            ray_y += [spec.y] * n
            ray_yaw += list(spec.yaw + offsets)
            ray_max += [spec.max_range] * n
        self._ray_x = np.array(ray_x)
        self._ray_y = np.array(ray_y)
        self._ray_yaw = np.array(ray_yaw)
        self._ray_max = np.array(ray_max)
        self._starts = np.array(starts, dtype=int)
        self._min = np.array([s.min_range for s in self.specs])
        self._max = np.array([s.max_range for s in self.specs])
        self._noise = np.array([s.noise_std for s in self.specs])
        self._sx = np.array([s.x for s in self.specs])
        self._sy = np.array([s.y for s in self.specs])

    @property
    def frame_ids(self) -> list[str]:
        return [s.frame_id for s in self.specs]

    @property
    def ray_count(self) -> int:
        return len(self._ray_x)

    def true_distances(self, pose) -> np.ndarray:
        """Noise-free nearest hit per sensor (``inf`` if none within max_range)."""
        x, y, yaw = (float(v) for v in pose)
        c, s = math.cos(yaw), math.sin(yaw)
        ox = x + c * self._ray_x - s * self._ray_y
        oy = y + s * self._ray_x + c * self._ray_y
        hits = self.world.ray_cast_many(ox, oy, self._ray_yaw + yaw, self._ray_max)
        return np.minimum.reduceat(hits, self._starts) if len(self.specs) else np.zeros(0)

    def read_array(self, pose) -> np.ndarray:
        """Readings in spec order as a numpy array (REP 117 values, see module docstring)."""
        if not len(self.specs):
            return np.zeros(0)
        if not all(math.isfinite(float(v)) for v in pose):
            return np.full(len(self.specs), np.nan)
        distances = self.true_distances(pose)
        if self.rng is not None:
            noise = self.rng.standard_normal(len(self.specs)) * self._noise
            distances = distances + noise  # inf stays inf
        readings = np.where(distances > self._max, np.inf, distances)
        readings = np.where(readings < self._min, -np.inf, readings)
        if self.world.obstacles or self.world.bounds is not None:
            # a sensor pushed through a surface (mounts may sit outside the footprint circle)
            x, y, yaw = (float(v) for v in pose)
            c, s = math.cos(yaw), math.sin(yaw)
            sx, sy = x + c * self._sx - s * self._sy, y + s * self._sx + c * self._sy
            buried = self.world.inside_obstacle_many(sx, sy)
            if self.world.bounds is not None:
                xmin, ymin, xmax, ymax = self.world.bounds
                buried |= (sx <= xmin) | (sx >= xmax) | (sy <= ymin) | (sy >= ymax)
            readings = np.where(buried, -np.inf, readings)
        return readings

    def read(self, pose) -> list[float]:
        """Readings in spec order (REP 117 values)."""
        return [float(v) for v in self.read_array(pose)]

    def read_dict(self, pose) -> dict[str, float]:
        return dict(zip(self.frame_ids, self.read(pose)))

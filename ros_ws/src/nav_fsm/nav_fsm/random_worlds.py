"""Seeded random worlds with a guaranteed free path, for the randomised navigation test and the
benchmark. A world is accepted only if a grid search finds a path from start to goal whose every
cell keeps ``clearance`` between the footprint and all obstacles and walls."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from quad_sim.world import World

from .scenario import Scenario


def random_convex_polygon(rng: np.random.Generator, center, radius_range=(0.15, 0.45), sides_range=(3, 7)):
    """A convex polygon: ``sides`` points at sorted random angles on a circle of random radius."""
    sides = int(rng.integers(sides_range[0], sides_range[1] + 1))
    radius = float(rng.uniform(*radius_range))
    angles = np.sort(rng.uniform(0.0, 2 * math.pi, sides))
    # keep the polygon fat: no gap between neighbouring vertices above 150°
    angles = np.sort(np.concatenate([angles, np.arange(0.0, 2 * math.pi, math.radians(150))]))[: max(sides, 3)]
    angles = np.unique(np.round(angles, 6))
    return np.column_stack((center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)))


def free_path_exists(world: World, start, goal, clearance: float, cell: float = 0.05) -> bool:
    """Breadth-first search on a grid over the bounds; a cell is free when its centre has
    ``world.clearance >= clearance`` and lies outside every obstacle."""
    if world.bounds is None:
        raise ValueError('free_path_exists needs a world with bounds')
    xmin, ymin, xmax, ymax = world.bounds
    xs = np.arange(xmin + cell / 2, xmax, cell)
    ys = np.arange(ymin + cell / 2, ymax, cell)
    gx, gy = np.meshgrid(xs, ys, indexing='ij')
    segments = world.segments
    a, b = segments[:, 0], segments[:, 1]
    d = b - a
    px, py = gx.reshape(-1, 1), gy.reshape(-1, 1)
    wx, wy = px - a[:, 0], py - a[:, 1]
    s = np.clip((wx * d[:, 0] + wy * d[:, 1]) / np.einsum('ij,ij->i', d, d), 0.0, 1.0)
    distance = np.hypot(wx - s * d[:, 0], wy - s * d[:, 1]).min(axis=1)
    inside = world.inside_obstacle_many(gx.reshape(-1), gy.reshape(-1))
    free = ((distance >= clearance) & ~inside).reshape(gx.shape)

    def cell_of(p):
        return (
            min(max(int((p[0] - xmin) / cell), 0), len(xs) - 1),
            min(max(int((p[1] - ymin) / cell), 0), len(ys) - 1),
        )

    s0, g0 = cell_of(start), cell_of(goal)
    if not (free[s0] and free[g0]):
        return False
    seen = np.zeros_like(free)
    seen[s0] = True
    queue = deque([s0])
    while queue:
        i, j = queue.popleft()
        if (i, j) == g0:
            return True
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            n = (i + di, j + dj)
            if 0 <= n[0] < free.shape[0] and 0 <= n[1] < free.shape[1] and free[n] and not seen[n]:
                seen[n] = True
                queue.append(n)
    return False


def random_scenario(
    seed: int,
    obstacles: int = 6,
    size=(5.0, 4.0),
    footprint_radius: float = 0.19,
    passage_margin: float = 0.25,
    time_limit: float = 150.0,
) -> Scenario:
    """Start near the left wall, goal near the right wall, ``obstacles`` random convex polygons in
    between, none within 0.6 m of start or goal; redrawn until a path with ``passage_margin`` of
    clearance around the footprint exists (so every passage is at least 2(r + margin) wide)."""
    rng = np.random.default_rng(seed)
    width, height = size
    bounds = [0.0, 0.0, width, height]
    for _ in range(200):
        start = (0.5, float(rng.uniform(0.6, height - 0.6)), float(rng.uniform(-math.pi, math.pi)))
        goal = (width - 0.5, float(rng.uniform(0.6, height - 0.6)), float(rng.uniform(-math.pi, math.pi)))
        polygons: list = []
        while len(polygons) < obstacles:
            centre = (float(rng.uniform(1.1, width - 1.1)), float(rng.uniform(0.4, height - 0.4)))
            poly = random_convex_polygon(rng, centre)
            if min(np.hypot(*(poly - np.array(p[:2])).T).min() for p in (start, goal)) < 0.6:
                continue
            polygons.append(poly.tolist())
        world = World(bounds=bounds, obstacles=polygons)
        if free_path_exists(world, start, goal, footprint_radius + passage_margin):
            return Scenario(world, start, goal, {}, time_limit, f'random_{seed}')
    raise RuntimeError(f'no solvable world found for seed {seed}')

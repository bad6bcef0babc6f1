"""world: loading, validation, ray casting, clearance and collisions against known geometry."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_sim.world import World

SQUARE = [[1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [1.0, 0.5]]


def test_wall_one_metre_ahead():
    world = World(bounds=[-1.0, -1.0, 1.0, 1.0])
    assert world.ray_cast(0.0, 0.0, 0.0, 5.0) == pytest.approx(1.0, abs=1e-12)
    assert world.ray_cast(0.0, 0.0, math.pi / 2, 5.0) == pytest.approx(1.0, abs=1e-12)
    assert world.ray_cast(0.0, 0.0, 0.0, 0.9) == math.inf  # beyond max_range
    assert World().ray_cast(0.0, 0.0, 0.0, 10.0) == math.inf  # empty world


def test_oblique_wall():
    world = World(bounds=[-1.0, -1.0, 1.0, 1.0])
    angle = math.radians(30)
    assert world.ray_cast(0.0, 0.0, angle, 5.0) == pytest.approx(1 / math.cos(angle), abs=1e-12)
    # diagonal wall x + y = 2 (triangle obstacle), ray along +x from origin hits at x = 2
    tri = World(obstacles=[[[2.0, 0.0], [0.0, 2.0], [3.0, 3.0]]])
    assert tri.ray_cast(0.0, 0.0, 0.0, 10.0) == pytest.approx(2.0)
    assert tri.ray_cast(0.0, 0.0, math.pi / 4, 10.0) == pytest.approx(math.sqrt(2.0))


def test_polygon_obstacle_and_vectorised_rays():
    world = World(obstacles=[SQUARE])
    assert world.ray_cast(0.0, 0.0, 0.0, 5.0) == pytest.approx(1.0)
    assert world.ray_cast(3.0, 0.0, math.pi, 5.0) == pytest.approx(1.0)
    assert world.ray_cast(0.0, 0.0, math.pi, 5.0) == math.inf  # behind the ray origin
    assert world.ray_cast(0.0, 1.0, 0.0, 5.0) == math.inf  # passes above
    xs = np.array([0.0, 0.0, 3.0])
    angles = np.array([0.0, math.pi, math.pi])
    out = world.ray_cast_many(xs, 0.0, angles, 5.0)
    assert out == pytest.approx([1.0, math.inf, 1.0])
    assert world.ray_cast(1.5, 0.0, 0.0, 5.0) == pytest.approx(0.5)  # from inside: the far edge


def test_clearance_inside_and_collisions():
    world = World(bounds=[-2.0, -2.0, 4.0, 2.0], obstacles=[SQUARE])
    assert world.clearance(0.0, 0.0) == pytest.approx(1.0)
    assert world.clearance(0.0, 1.5) == pytest.approx(0.5)  # top wall
    assert world.clearance(2.5, 1.0) == pytest.approx(math.hypot(0.5, 0.5))  # square's corner
    assert world.inside_obstacle(1.5, 0.0) and not world.inside_obstacle(0.5, 0.0)
    assert world.signed_clearance(1.5, 0.0) == pytest.approx(-0.5)
    assert world.signed_clearance(5.0, 0.0) == pytest.approx(-1.0)  # outside the walls
    assert not world.collides(0.0, 0.0, 0.19)
    assert world.collides(0.85, 0.0, 0.19)
    assert world.collides(1.5, 0.0, 0.19)  # fully inside
    assert world.collides(0.0, 1.9, 0.19)
    assert world.collides(10.0, 0.0, 0.19)
    # non-convex polygon (L shape): the notch is free space
    ell = World(obstacles=[[[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]])
    assert ell.inside_obstacle(0.5, 1.5) and not ell.inside_obstacle(1.5, 1.5)
    assert list(ell.inside_obstacle_many([0.5, 1.5, 0.5], [1.5, 1.5, 0.5])) == [True, False, True]


def test_from_dict_and_unknown_keys():
    world = World.from_dict({'bounds': [0, 0, 5, 4], 'obstacles': [SQUARE]})
    assert world.bounds == (0.0, 0.0, 5.0, 4.0) and len(world.obstacles) == 1
    assert len(world.segments) == 8
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['obstacle'\]"):
        World.from_dict({'obstacle': [SQUARE]})
    # a scenario file passes its own keys
    World.from_dict(
        {'bounds': [0, 0, 5, 4], 'start': [1, 1, 0], 'goal': [4, 3, 0]},
        extra_keys=('start', 'goal', 'time_limit', 'gains'),
    )
    with pytest.raises(ValueError, match='start'):
        World.from_dict({'bounds': [0, 0, 5, 4], 'start': [1, 1, 0]})
    assert World.from_dict(World.from_dict({'bounds': [0, 0, 5, 4], 'obstacles': [SQUARE]}).to_dict()).bounds == (
        0.0,
        0.0,
        5.0,
        4.0,
    )


@pytest.mark.parametrize(
    'data, message',
    [
        ({'bounds': [0, 0, 5]}, 'bounds'),
        ({'bounds': [5, 0, 0, 4]}, 'xmin < xmax'),
        ({'obstacles': [[[0, 0], [1, 0]]]}, 'at least 3 vertices'),
        ({'obstacles': [[[0, 0], [1, 0], [2, 0]]]}, 'zero area'),
        ({'obstacles': [[[0, 0], ['a', 0], [1, 1]]]}, 'numbers'),
        ({'obstacles': 'box'}, 'must be a list'),
        ([1, 2], 'mapping'),
    ],
)
def test_malformed_worlds_are_clear_errors(data, message):
    with pytest.raises(ValueError, match=message):
        World.from_dict(data)


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        World.load(tmp_path / 'none.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('bounds: [0, 0, 1, 1]\nwalls: []\n')
    with pytest.raises(ValueError, match=r'bad.yaml: unknown key'):
        World.load(bad)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('bounds: [0, 0\n')
    with pytest.raises(ValueError, match='not valid YAML'):
        World.load(broken)
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    assert World.load(empty).bounds is None


@settings(max_examples=200, deadline=None)
@given(st.floats(-1.9, 2.9), st.floats(-0.9, 1.9), st.floats(-math.pi, math.pi))
def test_ray_cast_in_a_rectangle_matches_the_closed_form(x, y, angle):
    xmin, ymin, xmax, ymax = -2.0, -1.0, 3.0, 2.0
    world = World(bounds=[xmin, ymin, xmax, ymax])
    c, s = math.cos(angle), math.sin(angle)
    candidates = []
    if abs(c) > 1e-12:
        candidates.append(((xmax if c > 0 else xmin) - x) / c)
    if abs(s) > 1e-12:
        candidates.append(((ymax if s > 0 else ymin) - y) / s)
    expected = min(candidates)
    assert world.ray_cast(x, y, angle, 100.0) == pytest.approx(expected, rel=1e-9, abs=1e-9)
    # and the clearance is the distance to the nearest side
    assert world.clearance(x, y) == pytest.approx(min(x - xmin, xmax - x, y - ymin, ymax - y), abs=1e-12)

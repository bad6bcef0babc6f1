"""The shipped world files load, and their documented free space is really free."""

import itertools
import math

import pytest

from quad_sim.world import World, world_file, worlds_directory

RADIUS = 0.195  # X80SV footprint (x80sv.yaml)


def polygon_gap(p, q):
    wp, wq = World(obstacles=[p]), World(obstacles=[q])
    return min(min(wq.clearance(*v) for v in p), min(wp.clearance(*v) for v in q))


def test_every_shipped_world_loads():
    names = sorted(p.stem for p in worlds_directory().glob('*.yaml'))
    assert {'empty_arena', 'office_room', 'corridor', 'cluttered'} <= set(names)
    for name in names:
        world = World.load(world_file(name))
        assert world.bounds is not None


@pytest.mark.parametrize(
    'name, free_points, min_gap',
    [
        ('empty_arena', [(0.0, 0.0), (4.5, -4.5)], None),
        ('office_room', [(0.0, 0.0), (1.0, 1.0)], 0.55),  # §6.2 start and goal
        ('corridor', [(0.6, 0.6), (8.0, 0.6), (8.0, 5.5), (4.0, 0.8)], None),
        ('cluttered', [(0.0, 0.0), (5.0, 5.0)], 0.6),
    ],
)
def test_documented_points_are_free_and_passages_wide(name, free_points, min_gap):
    world = World.load(world_file(name))
    for x, y in free_points:
        assert not world.collides(x, y, RADIUS), (name, x, y)
    if min_gap is not None:
        walls = World(bounds=world.bounds)
        for p, q in itertools.combinations(world.obstacles, 2):
            assert polygon_gap(p, q) >= min_gap - 1e-9
        for p in world.obstacles:
            d = min(walls.clearance(*v) for v in p)
            assert d < 1e-9 or d >= min_gap - 1e-9  # touching the wall, or passable


def test_office_box_blocks_the_straight_path():
    world = World.load(world_file('office_room'))
    diagonal = math.atan2(1.0, 1.0)
    assert world.ray_cast(0.0, 0.0, diagonal, math.sqrt(2)) < 0.6


def test_corridor_is_1_2_m_wide():
    world = World.load(world_file('corridor'))
    assert world.ray_cast(2.0, 0.0 + 1e-9, math.pi / 2, 5.0) == pytest.approx(1.2)
    assert world.ray_cast(7.4 + 1e-9, 3.0, 0.0, 5.0) == pytest.approx(1.2)


def test_world_file_lookup_errors():
    with pytest.raises(FileNotFoundError, match='shipped worlds'):
        world_file('no_such_world')
    assert world_file('office_room.yaml') == world_file('office_room')


# ---------------------------------------------------------------- issue 16, items 9 and 10
@pytest.mark.parametrize(
    'vertices, edges',
    [
        ([[0, 0], [2, 0], [0, 2], [2, 2]], (1, 3)),  # symmetric bow-tie (zero area: was rejected)
        ([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], (0, 2)),  # asymmetric: non-zero area, was accepted
        ([[0, 0], [3, 0], [3, 3], [1, 3], [1, -1], [0, -1]], (0, 3)),
        ([[0, 0], [4, 0], [4, 4], [2, 0], [0, 4]], (0, 2)),  # a vertex touching another edge
        ([[0, 0], [4, 0], [4, 4], [0, 4], [2, 0]], (0, 4)),  # an edge folding back over its neighbour
        ([[0, 0], [1, 0], [1, 0], [0, 1]], (1, 2)),  # a repeated vertex
    ],
)
def test_self_intersecting_polygons_are_rejected(vertices, edges):
    from quad_sim.world import self_intersection
    import numpy as np

    assert self_intersection(np.array(vertices, dtype=float)) == edges
    with pytest.raises(ValueError, match=r'obstacle 0: polygon (is self-intersecting|has zero area)'):
        World(obstacles=[vertices])


@pytest.mark.parametrize(
    'vertices',
    [
        [[0, 0], [1, 0], [0, 1]],
        [[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]],  # concave
        [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [2, 2], [2, 3], [0, 3]],  # C shape
        [[0, 0], [1, 0], [2, 0], [2, 2], [0, 2]],  # collinear neighbours, same direction
    ],
)
def test_simple_polygons_are_accepted(vertices):
    from quad_sim.world import self_intersection
    import numpy as np

    assert self_intersection(np.array(vertices, dtype=float)) is None
    assert len(World(obstacles=[vertices]).obstacles) == 1


def test_a_non_utf8_world_file_error_names_the_file(tmp_path):
    path = tmp_path / 'latin1_world.yaml'
    path.write_bytes('# Größe\nbounds: [0, 0, 1, 1]\n'.encode('latin-1'))
    with pytest.raises(ValueError) as error:
        World.load(path)
    assert str(path) in str(error.value) and 'UTF-8' in str(error.value)
    assert '\n' not in str(error.value)

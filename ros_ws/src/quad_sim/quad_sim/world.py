"""A 2-D world of straight walls and polygon obstacles (world file format: docs/architecture.md §3.5).

```yaml
bounds: [xmin, ymin, xmax, ymax]   # outer walls, metres (optional)
obstacles:                          # polygons, vertices in order, metres (optional)
  - [[x1, y1], [x2, y2], [x3, y3]]
```

All geometry is kept as one array of segments (start point ``a``, direction ``d = b − a``), so a
ray cast, a clearance query or a collision check is one vectorised numpy expression over every
segment (and, for many rays, over rays × segments).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

WORLD_KEYS = ('bounds', 'obstacles')
_EPS = 1e-12


class World:
    """Walls (the ``bounds`` rectangle) and closed polygon obstacles."""

    def __init__(self, bounds=None, obstacles=()):
        self.bounds = None
        if bounds is not None:
            b = [float(v) for v in _as_list(bounds, 'bounds')]
            if len(b) != 4 or not all(math.isfinite(v) for v in b):
                raise ValueError(f'bounds must be [xmin, ymin, xmax, ymax] (finite), got {bounds!r}')
            if not (b[0] < b[2] and b[1] < b[3]):
                raise ValueError(f'bounds need xmin < xmax and ymin < ymax, got {b}')
            self.bounds = tuple(b)
        self.obstacles = tuple(_polygon(p, i) for i, p in enumerate(_as_list(obstacles or (), 'obstacles')))

        starts, ends, owner = [], [], []
        if self.bounds is not None:
            xmin, ymin, xmax, ymax = self.bounds
            corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
            starts.append(corners)
            ends.append(np.roll(corners, -1, axis=0))
            owner.append(np.full(4, -1))
        for index, poly in enumerate(self.obstacles):
            starts.append(poly)
            ends.append(np.roll(poly, -1, axis=0))
            owner.append(np.full(len(poly), index))
        if starts:
            self._a = np.concatenate(starts)
            self._b = np.concatenate(ends)
            self._owner = np.concatenate(owner)
        else:
            self._a = np.zeros((0, 2))
            self._b = np.zeros((0, 2))
            self._owner = np.zeros(0, dtype=int)
        self._d = self._b - self._a
        self._len2 = np.einsum('ij,ij->i', self._d, self._d)
        self._ax, self._ay = self._a[:, 0].copy(), self._a[:, 1].copy()
        self._dx, self._dy = self._d[:, 0].copy(), self._d[:, 1].copy()
        with np.errstate(divide='ignore'):
            self._inv_len2 = np.where(self._len2 > 0, 1.0 / self._len2, 0.0)  # zero-length edges: s = 0
        obstacle_edges = self._owner >= 0
        self._poly_a = self._a[obstacle_edges]
        self._poly_b = self._b[obstacle_edges]
        self._poly_owner = self._owner[obstacle_edges]
        self._pax, self._pay = self._poly_a[:, 0].copy(), self._poly_a[:, 1].copy()
        self._pby = self._poly_b[:, 1].copy()
        rise = self._poly_b[:, 1] - self._poly_a[:, 1]
        with np.errstate(divide='ignore', invalid='ignore'):
            # x per unit y along each edge; horizontal edges never straddle a point, so 0 is safe
            self._slope = np.where(rise != 0, (self._poly_b[:, 0] - self._poly_a[:, 0]) / rise, 0.0)
        self._poly_starts = (
            np.concatenate([[0], np.cumsum([len(p) for p in self.obstacles])[:-1]]).astype(int)
            if self.obstacles
            else np.zeros(0, dtype=int)
        )

    # ------------------------------------------------------------------ construction from files
    @classmethod
    def from_dict(cls, data, extra_keys=(), source: str = 'world') -> 'World':
        """Build from a parsed world (or scenario) mapping; keys other than ``bounds``,
        ``obstacles`` and ``extra_keys`` are an error (docs/architecture.md §3)."""
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ValueError(f'{source}: a world file must be a mapping, got {type(data).__name__}')
        allowed = set(WORLD_KEYS) | set(extra_keys)
        unknown = sorted(str(k) for k in data if k not in allowed)
        if unknown:
            raise ValueError(f'{source}: unknown key(s) {unknown}; allowed keys are {sorted(allowed)}')
        try:
            return cls(bounds=data.get('bounds'), obstacles=data.get('obstacles') or ())
        except ValueError as exc:
            raise ValueError(f'{source}: {exc}') from None

    @classmethod
    def load(cls, path, extra_keys=()) -> 'World':
        return cls.from_dict(read_yaml_file(path, 'world'), extra_keys=extra_keys, source=str(path))

    def to_dict(self) -> dict:
        data = {}
        if self.bounds is not None:
            data['bounds'] = list(self.bounds)
        data['obstacles'] = [p.tolist() for p in self.obstacles]
        return data

    @property
    def segments(self) -> np.ndarray:
        """All wall and obstacle edges, shape (n, 2, 2): ``[[ax, ay], [bx, by]]``."""
        return np.stack([self._a, self._b], axis=1)

    # ------------------------------------------------------------------ queries
    def ray_cast_many(self, x, y, angle, max_range) -> np.ndarray:
        """Distances along many rays (arrays broadcast together); ``inf`` where nothing is hit
        within ``max_range``."""
        x, y, angle, max_range = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, angle, max_range)))
        shape = x.shape
        px, py = x.reshape(-1, 1), y.reshape(-1, 1)
        ux, uy = np.cos(angle).reshape(-1, 1), np.sin(angle).reshape(-1, 1)
        if len(self._a) == 0:
            return np.full(shape, np.inf)
        ax, ay = self._a[:, 0], self._a[:, 1]
        dx, dy = self._d[:, 0], self._d[:, 1]
        # p + t·u = a + s·d  →  t = (w × d)/(u × d), s = (w × u)/(u × d), w = a − p
        wx, wy = ax - px, ay - py
        denom = ux * dy - uy * dx
        with np.errstate(all='ignore'):  # (near-)parallel rays: masked out below
            t = (wx * dy - wy * dx) / denom
            s = (wx * uy - wy * ux) / denom
        hit = (np.abs(denom) > _EPS) & (t >= 0.0) & (s >= -1e-12) & (s <= 1.0 + 1e-12)
        t = np.where(hit, t, np.inf).min(axis=1)
        t = np.where(t <= max_range.reshape(-1), t, np.inf)
        return t.reshape(shape)

    def ray_cast(self, x: float, y: float, angle: float, max_range: float = math.inf) -> float:
        """Distance from (x, y) along ``angle`` to the first wall/obstacle edge, or ``math.inf``
        if none lies within ``max_range``."""
        return float(self.ray_cast_many(x, y, angle, max_range))

    def inside_obstacle(self, x: float, y: float) -> bool:
        """Whether (x, y) lies strictly inside any obstacle polygon (even-odd rule)."""
        return bool(self._inside_any(x, y))

    def inside_bounds(self, x: float, y: float) -> bool:
        if self.bounds is None:
            return True
        xmin, ymin, xmax, ymax = self.bounds
        return xmin < x < xmax and ymin < y < ymax

    def inside_obstacle_many(self, x, y) -> np.ndarray:
        """Vectorised :meth:`inside_obstacle` over arrays of points (even-odd rule per polygon)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        if len(self._poly_a) == 0:
            return np.zeros(x.shape, dtype=bool)
        px, py = x.reshape(-1, 1), y.reshape(-1, 1)
        ax, ay = self._poly_a[:, 0], self._poly_a[:, 1]
        bx, by = self._poly_b[:, 0], self._poly_b[:, 1]
        straddles = (ay > py) != (by > py)
        with np.errstate(divide='ignore', invalid='ignore'):
            x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
        crossings = (straddles & (x_cross > px)).astype(np.int64)
        per_polygon = np.add.reduceat(crossings, self._poly_starts, axis=1)
        return np.any(per_polygon % 2 == 1, axis=1).reshape(x.shape)

    def _inside_any(self, x, y) -> bool:
        if len(self._poly_a) == 0:
            return False
        straddles = (self._pay > y) != (self._pby > y)
        crossings = straddles & (self._pax + (y - self._pay) * self._slope > x)
        if not crossings.any():
            return False
        counts = np.bincount(self._poly_owner[crossings], minlength=len(self.obstacles))
        return bool(np.any(counts & 1))

    def clearance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest wall or obstacle edge (``inf`` in an empty world)."""
        if len(self._a) == 0:
            return math.inf
        wx = x - self._ax
        wy = y - self._ay
        s = (wx * self._dx + wy * self._dy) * self._inv_len2
        np.clip(s, 0.0, 1.0, out=s)
        wx -= s * self._dx
        wy -= s * self._dy
        return math.sqrt(float((wx * wx + wy * wy).min()))

    def signed_clearance(self, x: float, y: float) -> float:
        """:meth:`clearance`, negated when (x, y) is inside an obstacle or outside the bounds."""
        distance = self.clearance(x, y)
        if not self.inside_bounds(x, y) or self._inside_any(x, y):
            return -distance
        return distance

    def collides(self, x: float, y: float, radius: float) -> bool:
        """Whether a circular footprint of ``radius`` at (x, y) touches a wall or an obstacle."""
        return self.signed_clearance(x, y) < radius


def _as_list(value, what):
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, '__iter__'):
        raise ValueError(f'{what} must be a list, got {value!r}')
    return list(value)


def _polygon(vertices, index) -> np.ndarray:
    try:
        poly = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'obstacle {index}: vertices must be [[x, y], ...] numbers, got {vertices!r}') from None
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
        raise ValueError(f'obstacle {index}: need at least 3 vertices [[x, y], ...], got {vertices!r}')
    if not np.all(np.isfinite(poly)):
        raise ValueError(f'obstacle {index}: vertices must be finite')
    x, y = poly[:, 0], poly[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if abs(area) < 1e-12:
        raise ValueError(f'obstacle {index}: polygon has zero area')
    crossing = self_intersection(poly)
    if crossing is not None:
        i, j = crossing
        raise ValueError(
            f'obstacle {index}: polygon is self-intersecting (edge {i} from vertex {i} '
            f'meets edge {j} from vertex {j}); list the vertices in order around the boundary'
        )
    return poly


def _cross(ux, uy, vx, vy):
    return ux * vy - uy * vx


def self_intersection(poly: np.ndarray) -> tuple[int, int] | None:
    """The first pair of edges (i, j), i < j, of a closed polygon that touch anywhere other than
    at the vertex two neighbouring edges share, or None for a simple polygon.

    Edge k runs from vertex k to vertex k + 1 (mod n). Non-neighbouring edges p1p2, q1q2 meet when
    the orientation tests o(q1, q2, p1)·o(q1, q2, p2) ≤ 0 and o(p1, p2, q1)·o(p1, p2, q2) ≤ 0, and,
    for collinear edges, their extents along the line overlap. Neighbouring edges meet elsewhere
    only when they are collinear and fold back over each other; a repeated vertex (an edge of zero
    length) also counts. Orientation values within a tolerance relative to the polygon's size
    count as zero, so touching counts as meeting. Raises nothing; O(n²) vectorised."""
    poly = np.asarray(poly, dtype=float)
    n = len(poly)
    a = poly
    d = np.roll(poly, -1, axis=0) - poly
    scale = float(np.max(np.abs(poly - poly.mean(axis=0)))) or 1.0
    eps = 1e-9 * scale * scale
    length2 = np.einsum('ij,ij->i', d, d)
    short = np.flatnonzero(length2 <= (1e-9 * scale) ** 2)
    if len(short):
        k = int(short[0])
        return (k, (k + 1) % n) if k + 1 < n else (0, k)
    # neighbours k, k + 1: collinear and pointing back
    nxt = np.roll(d, -1, axis=0)
    fold = (np.abs(_cross(d[:, 0], d[:, 1], nxt[:, 0], nxt[:, 1])) <= eps) & (np.einsum('ij,ij->i', d, nxt) < 0)
    if fold.any():
        k = int(np.flatnonzero(fold)[0])
        return (k, k + 1) if k + 1 < n else (0, k)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return None
    p1, r = a[i], d[i]
    q1, s = a[j], d[j]

    def orient(origin, direction, point):
        value = _cross(direction[:, 0], direction[:, 1], point[:, 0] - origin[:, 0], point[:, 1] - origin[:, 1])
        return np.where(np.abs(value) <= eps, 0.0, np.sign(value))

    o1, o2 = orient(q1, s, p1), orient(q1, s, p1 + r)
    o3, o4 = orient(p1, r, q1), orient(p1, r, q1 + s)
    meet = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    collinear = (o1 == 0) & (o2 == 0)
    if collinear.any():
        # project both edges on edge i's direction: the extents must overlap
        rr = np.einsum('ij,ij->i', r, r)
        t0 = np.einsum('ij,ij->i', q1 - p1, r) / rr
        t1 = np.einsum('ij,ij->i', q1 + s - p1, r) / rr
        overlap = (np.maximum(t0, t1) >= -1e-9) & (np.minimum(t0, t1) <= 1.0 + 1e-9)
        meet = np.where(collinear, overlap, meet)
    hits = np.flatnonzero(meet)
    if len(hits) == 0:
        return None
    return int(i[hits[0]]), int(j[hits[0]])


def worlds_directory() -> Path:
    """The directory of the world files shipped with quad_sim (installed share dir, else source)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        path = Path(get_package_share_directory('quad_sim')) / 'worlds'
        if path.is_dir():
            return path
    except Exception:  # not installed / no ament index: use the source tree
        pass
    return Path(__file__).resolve().parent.parent / 'worlds'


def world_file(name: str) -> Path:
    """Resolve a world: an existing path as given, else a shipped world by name
    (``'office_room'`` or ``'office_room.yaml'``)."""
    path = Path(name)
    if path.is_file():
        return path
    stem = path.name if path.suffix in ('.yaml', '.yml') else f'{path.name}.yaml'
    source_tree = Path(__file__).resolve().parent.parent / 'worlds'
    for directory in (worlds_directory(), source_tree):
        if (directory / stem).is_file():
            return directory / stem
    available = sorted(p.stem for p in worlds_directory().glob('*.yaml'))
    raise FileNotFoundError(f'world file not found: {name} (shipped worlds: {available})')


def read_yaml_file(path, kind: str):
    """The parsed content of a world or scenario file, with one clear error naming the file for a
    missing file (FileNotFoundError), a file that is not UTF-8 text or not valid YAML (ValueError)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'{kind} file not found: {path}')
    with open(path, encoding='utf-8') as handle:
        try:
            return yaml.safe_load(handle)
        except UnicodeDecodeError as exc:
            raise ValueError(f'{path}: not a UTF-8 text {kind} file (byte {exc.start}: {exc.reason})') from None
        except yaml.YAMLError as exc:
            raise ValueError(f'{path}: not valid YAML: {exc}') from None

"""A small TF buffer: the transform tree from ``/tf`` and ``/tf_static``, and chain lookups.

What a node needs of tf2_ros's ``Buffer`` + ``TransformListener`` to transform a goal, without
tf2 (not on the PyPI route). The core (:class:`TransformBuffer`, :class:`Transform`) imports no
rclpy; :func:`listen` is the thin subscriber helper. tf2's conventions (geometry2, Jazzy):

* a TransformStamped with ``header.frame_id`` = parent and ``child_frame_id`` = child is the pose
  of the child frame in the parent frame: ``p_parent = T · p_child``. Every frame has at most one
  parent (a tree); a transform that would give a frame a second parent replaces the old edge,
  as tf2 does.
* frame ids carry no leading ``/``; such an id (and an empty one, or parent == child) is refused
  with a reason and counted, never stored.
* static transforms (``/tf_static``) hold for all time; dynamic ones (``/tf``) are kept for
  ``cache_time`` seconds and interpolated (linear in translation, slerp in rotation) between the
  samples around the requested time; no extrapolation beyond the newest or oldest sample.
* ``lookup(target, source)`` returns the transform taking points in ``source`` to ``target``
  (tf2's ``lookupTransform(target_frame, source_frame, time)``). ``time=None`` is tf2's
  ``TimePointZero``: the latest time at which every dynamic edge of the chain has data.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any, Iterable

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


class TransformError(LookupError):
    """A lookup that cannot be answered: unknown frame, no common tree, or no data at that time."""


@dataclass(frozen=True)
class Transform:
    """A rigid transform: rotate by the unit quaternion ``rotation`` (x, y, z, w), then translate."""

    translation: Vector = (0.0, 0.0, 0.0)
    rotation: Quaternion = (0.0, 0.0, 0.0, 1.0)

    def __mul__(self, other: Transform) -> Transform:
        """The composition ``self · other`` (apply ``other`` first)."""
        t = _add(self.translation, _rotate(self.rotation, other.translation))
        return Transform(t, _normalise(_qmul(self.rotation, other.rotation)))

    def inverse(self) -> Transform:
        """The transform undoing this one."""
        conj = _conjugate(self.rotation)
        x, y, z = _rotate(conj, self.translation)
        return Transform((-x, -y, -z), conj)

    def apply(self, point: Iterable[float]) -> Vector:
        """The point ``point`` (x, y, z) expressed in the parent frame."""
        px, py, pz = (float(v) for v in point)
        return _add(self.translation, _rotate(self.rotation, (px, py, pz)))

    def apply_pose(self, position: Iterable[float], orientation: Quaternion) -> tuple[Vector, Quaternion]:
        """A pose (position, orientation quaternion) expressed in the parent frame."""
        return self.apply(position), _normalise(_qmul(self.rotation, tuple(orientation)))  # type: ignore[arg-type]


def frame_problem(frame_id: str) -> str | None:
    """Why ``frame_id`` is not a valid tf2 frame id, or None."""
    if not frame_id:
        return 'empty frame id'
    if frame_id.startswith('/'):
        return f"frame id {frame_id!r} starts with '/' (tf2 frame ids do not; use {frame_id.lstrip('/')!r})"
    return None


@dataclass
class _Edge:
    parent: str
    static: bool
    stamps: list[float] = field(default_factory=list)
    transforms: list[Transform] = field(default_factory=list)


class TransformBuffer:
    """The transform tree of the graph; see the module docstring for the conventions.

    ``rejected`` counts transforms refused by :meth:`set_transform` (bad frame ids, non-finite
    numbers); ``last_rejection`` says why the last one was.
    """

    def __init__(self, cache_time: float = 10.0):
        if not (cache_time > 0 and math.isfinite(cache_time)):
            raise ValueError(f'cache_time must be a positive number of seconds, got {cache_time!r}')
        self.cache_time = float(cache_time)
        self._edges: dict[str, _Edge] = {}
        self.rejected = 0
        self.last_rejection = ''

    # ------------------------------------------------------------------ filling
    def set_transform(self, parent: str, child: str, transform: Transform, stamp: float, static: bool) -> bool:
        """Store the pose of ``child`` in ``parent`` at ``stamp`` [s]; returns False if refused."""
        problem = frame_problem(parent) or frame_problem(child)
        if problem is None and parent == child:
            problem = f'transform from {parent!r} to itself'
        numbers = (*transform.translation, *transform.rotation, stamp)
        if problem is None and not all(math.isfinite(v) for v in numbers):
            problem = f'non-finite transform {parent!r} -> {child!r}'
        if problem is None and abs(math.sqrt(sum(q * q for q in transform.rotation)) - 1.0) > 1e-3:
            problem = f'rotation of {parent!r} -> {child!r} is not a unit quaternion'
        if problem is not None:
            self.rejected += 1
            self.last_rejection = problem
            return False
        transform = Transform(transform.translation, _normalise(transform.rotation))
        edge = self._edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static or static:
            edge = _Edge(parent, static)
            self._edges[child] = edge
        if static:
            edge.stamps, edge.transforms = [stamp], [transform]
            return True
        index = bisect.bisect_left(edge.stamps, stamp)
        if index < len(edge.stamps) and edge.stamps[index] == stamp:
            edge.transforms[index] = transform
        else:
            edge.stamps.insert(index, stamp)
            edge.transforms.insert(index, transform)
        oldest = edge.stamps[-1] - self.cache_time
        drop = bisect.bisect_left(edge.stamps, oldest)
        if drop:
            del edge.stamps[:drop], edge.transforms[:drop]
        return True

    # ------------------------------------------------------------------ queries
    @property
    def frames(self) -> set[str]:
        """Every frame id the buffer knows (parents and children)."""
        return set(self._edges) | {edge.parent for edge in self._edges.values()}

    def parent(self, frame: str) -> str | None:
        """The parent of ``frame``, or None for a root or an unknown frame."""
        edge = self._edges.get(frame)
        return None if edge is None else edge.parent

    def can_transform(self, target: str, source: str, time: float | None = None) -> bool:
        """Whether :meth:`lookup` would succeed."""
        try:
            self.lookup(target, source, time)
        except TransformError:
            return False
        return True

    def lookup(self, target: str, source: str, time: float | None = None) -> Transform:
        """The transform taking coordinates in ``source`` to ``target`` at ``time`` (None: latest common).

        Raises :class:`TransformError` with a reason for an invalid or unknown frame id, frames in
        different trees, or a time outside the buffered data of a dynamic edge.
        """
        for frame in (target, source):
            problem = frame_problem(frame)
            if problem:
                raise TransformError(problem)
            if frame not in self.frames:
                raise TransformError(
                    f'frame {frame!r} does not exist (known frames: {", ".join(sorted(self.frames)) or "none"})'
                )
        if target == source:
            return Transform()
        source_chain = self._chain(source)
        target_chain = self._chain(target)
        common = next((f for f in source_chain if f in set(target_chain)), None)
        if common is None:
            raise TransformError(
                f'frames {target!r} and {source!r} are not part of the same tree '
                f'(roots {target_chain[-1]!r} and {source_chain[-1]!r})'
            )
        up = source_chain[: source_chain.index(common)]
        down = target_chain[: target_chain.index(common)]
        if time is None:
            time = self._latest_common_time(up + down)
        to_common_from_source = Transform()
        for frame in reversed(up):  # common ... parent(source) · source
            to_common_from_source = to_common_from_source * self._edge_at(frame, time)
        to_common_from_target = Transform()
        for frame in reversed(down):
            to_common_from_target = to_common_from_target * self._edge_at(frame, time)
        return to_common_from_target.inverse() * to_common_from_source

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while frame in self._edges:
            frame = self._edges[frame].parent
            if frame in chain:  # a loop (a → b, b → a): tf2 reports it too
                raise TransformError(f'the transform tree has a loop through {frame!r}')
            chain.append(frame)
        return chain

    def _latest_common_time(self, children: list[str]) -> float:
        dynamic = [self._edges[c] for c in children if not self._edges[c].static]
        if not dynamic:
            return 0.0
        return min(edge.stamps[-1] for edge in dynamic)

    def _edge_at(self, child: str, time: float) -> Transform:
        edge = self._edges[child]
        if edge.static:
            return edge.transforms[0]
        stamps = edge.stamps
        if not stamps[0] - 1e-9 <= time <= stamps[-1] + 1e-9:
            raise TransformError(
                f'no {edge.parent!r} -> {child!r} transform at t = {time:.3f} s (data from '
                f'{stamps[0]:.3f} to {stamps[-1]:.3f} s; extrapolation is not done)'
            )
        index = bisect.bisect_left(stamps, time)
        if index < len(stamps) and abs(stamps[index] - time) <= 1e-9 or index == 0:
            return edge.transforms[min(index, len(stamps) - 1)]
        if index >= len(stamps):
            return edge.transforms[-1]
        t0, t1 = stamps[index - 1], stamps[index]
        return _interpolate(edge.transforms[index - 1], edge.transforms[index], (time - t0) / (t1 - t0))


def _interpolate(a: Transform, b: Transform, s: float) -> Transform:
    translation = tuple(x + s * (y - x) for x, y in zip(a.translation, b.translation))
    return Transform(translation, _slerp(a.rotation, b.rotation, s))  # type: ignore[arg-type]


def _slerp(q0: Quaternion, q1: Quaternion, s: float) -> Quaternion:
    dot = sum(a * b for a, b in zip(q0, q1))
    if dot < 0.0:  # the shorter way round
        q1, dot = (-q1[0], -q1[1], -q1[2], -q1[3]), -dot
    if dot > 0.9995:
        return _normalise(tuple(a + s * (b - a) for a, b in zip(q0, q1)))  # type: ignore[arg-type]
    theta = math.acos(min(dot, 1.0))
    w0, w1 = math.sin((1 - s) * theta) / math.sin(theta), math.sin(s * theta) / math.sin(theta)
    return _normalise(tuple(w0 * a + w1 * b for a, b in zip(q0, q1)))  # type: ignore[arg-type]


def _qmul(a: Quaternion, b: Quaternion) -> Quaternion:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _conjugate(q: Quaternion) -> Quaternion:
    return (-q[0], -q[1], -q[2], q[3])


def _normalise(q: Quaternion) -> Quaternion:
    norm = math.sqrt(sum(v * v for v in q))
    return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)


def _rotate(q: Quaternion, v: Vector) -> Vector:
    x, y, z, w = _qmul(_qmul(q, (v[0], v[1], v[2], 0.0)), _conjugate(q))
    return (x, y, z)


def _add(a: Vector, b: Vector) -> Vector:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


# ----------------------------------------------------------------------------- ROS helper


def add_message(buffer: TransformBuffer, message: Any, static: bool) -> int:
    """Store every TransformStamped of a tf2_msgs/TFMessage; returns how many were accepted."""
    accepted = 0
    for ts in message.transforms:
        t, r = ts.transform.translation, ts.transform.rotation
        stamp = ts.header.stamp.sec + ts.header.stamp.nanosec * 1e-9
        accepted += buffer.set_transform(
            ts.header.frame_id, ts.child_frame_id, Transform((t.x, t.y, t.z), (r.x, r.y, r.z, r.w)), stamp, static
        )
    return accepted


def listen(node: Any, buffer: TransformBuffer) -> tuple[Any, Any]:
    """Subscribe ``node`` to ``/tf`` and ``/tf_static`` into ``buffer`` (tf2_ros TransformListener's
    QoS: depth 100 reliable; transient local for the static topic). Returns both subscriptions."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    dynamic_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
    static_qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    return (
        node.create_subscription(TFMessage, '/tf', lambda m: add_message(buffer, m, False), dynamic_qos),
        node.create_subscription(TFMessage, '/tf_static', lambda m: add_message(buffer, m, True), static_qos),
    )

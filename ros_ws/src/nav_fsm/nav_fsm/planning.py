"""The point-mass planning model and its behaviour vectors (§3.1.2.2.1–3.1.2.2.4).

The planner treats the robot as the point mass ẋ = u_m (3.22); each behaviour is a vector field
u_m(x). Positions and vectors are 2-element numpy arrays in the world frame.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import rotate


def integrate_point_mass(x, u, dt: float) -> np.ndarray:
    """The planning model ẋ = 0·x + I·u_m (3.22), exactly integrated over ``dt`` for a held u_m."""
    return np.asarray(x, dtype=float) + dt * np.asarray(u, dtype=float)


def go_to_goal_gain(distance, a: float, b: float):
    """K(‖e‖) of Figure 3.9a: K = a(1 − e^{−b‖e‖})/‖e‖, K(0) = a·b.

    K falls with the distance while ‖u‖ = K‖e‖ = a(1 − e^{−b‖e‖}) rises to, and never exceeds,
    ``a``: the robot does not go faster further away from the goal, and near it ė = −K e converges
    exponentially with rate a·b. Works on scalars and arrays.
    """
    if np.ndim(distance) == 0:
        distance = float(distance)
        return a * -math.expm1(-b * distance) / distance if distance > 1e-9 else a * b
    distance = np.asarray(distance, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(distance > 1e-9, a * -np.expm1(-b * distance) / distance, a * b)


def go_to_goal(position, goal, a: float, b: float) -> np.ndarray:
    """u_GTG = K(‖e‖) e, e = x_g − x (§3.1.2.2.1)."""
    e = np.asarray(goal, dtype=float) - np.asarray(position, dtype=float)
    return go_to_goal_gain(math.hypot(e[0], e[1]), a, b) * e


def avoid_obstacle_gain(distance, c: float, epsilon: float):
    """K(‖e‖) of Figure 3.9b: K = c/(‖e‖(‖e‖² + ε)), so ‖u‖ = c/(‖e‖² + ε): largest (c/ε) at the
    obstacle and falling off with the square of the distance."""
    distance = np.maximum(np.asarray(distance, dtype=float), 1e-9)
    gain = c / (distance * (distance * distance + epsilon))
    return gain if gain.ndim else float(gain)


def avoid_obstacles(position, points, c: float, epsilon: float, body_radius: float = 0.0, influence: float = math.inf):
    """u_AO = −K(‖e‖) e, e = x_o − x (§3.1.2.2.2), averaged over the obstacle points.

    ‖e‖ is taken from the robot's footprint (distance to the centre minus ``body_radius``); only
    points within ``influence`` of the footprint count. Averaging (rather than summing) keeps the
    magnitude that of one obstacle however many sensors (and remembered readings) see the same wall. Returns
    ``(u_ao, clearance)``: the vector (zeros if no point counts) and the smallest footprint
    clearance over all points (``inf`` if none).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros(2), math.inf
    e = points - np.asarray(position, dtype=float)
    centre_distance = np.hypot(e[:, 0], e[:, 1])
    clearance = centre_distance - body_radius
    closest = float(clearance.min())
    near = clearance <= influence
    if not np.any(near):
        return np.zeros(2), closest
    e, centre_distance, clearance = e[near], centre_distance[near], clearance[near]
    magnitude = c / (np.maximum(clearance, 0.0) ** 2 + epsilon)
    unit = e / np.maximum(centre_distance, 1e-9)[:, None]
    weight = magnitude / magnitude.sum()
    return -((weight * magnitude)[:, None] * unit).sum(axis=0), closest


def nearest_boundary(position, points, body_radius: float = 0.0, band: float = 0.1):
    """u_AO of the boundary being followed: the mean unit vector from the obstacle points within
    ``band`` of the nearest one towards the robot, and the footprint clearance of the nearest.

    Follow-wall rotates this local u_AO (3.26)–(3.27). The u_AO of all points in range is the wrong
    normal where two boundaries are in view (a corridor mouth, a wall end next to the arena wall):
    their mean points along neither. Returns ``(zeros, inf)`` without points.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros(2), math.inf
    e = points - np.asarray(position, dtype=float)
    centre_distance = np.maximum(np.hypot(e[:, 0], e[:, 1]), 1e-9)
    clearance = centre_distance - body_radius
    closest = float(clearance.min())
    near = clearance <= closest + band
    normal = -(e[near] / centre_distance[near, None]).mean(axis=0)
    norm = math.hypot(normal[0], normal[1])
    if norm < 1e-9:  # points all round cancel: fall back to away from the nearest one
        k = int(np.argmin(clearance))
        normal, norm = -e[k] / centre_distance[k], 1.0
    return normal / norm, closest


def blending_weight(delta: float, beta: float) -> float:
    """α(Δ) = 1 − e^{−βΔ} (3.24)."""
    return -math.expm1(-beta * max(delta, 0.0))


def blend(u_gtg, u_ao, delta: float, beta: float) -> np.ndarray:
    """u_GTG,AO = α(Δ) u_GTG + (1 − α(Δ)) u_AO (3.23)."""
    alpha = blending_weight(delta, beta)
    return alpha * np.asarray(u_gtg, dtype=float) + (1.0 - alpha) * np.asarray(u_ao, dtype=float)


CLOCKWISE = 'cw'
COUNTER_CLOCKWISE = 'ccw'


def follow_wall(u_ao, direction: str, delta_scale: float = 1.0) -> np.ndarray:
    """u_FW^cc = δ R(π/2) u_AO (3.26), u_FW^c = δ R(−π/2) u_AO (3.27), R from (3.25).

    Counter-clockwise keeps the obstacle on the robot's left, clockwise on its right.
    """
    if direction == COUNTER_CLOCKWISE:
        return delta_scale * rotate(u_ao, math.pi / 2)
    if direction == CLOCKWISE:
        return delta_scale * rotate(u_ao, -math.pi / 2)
    raise ValueError(f'follow-wall direction must be {CLOCKWISE!r} or {COUNTER_CLOCKWISE!r}, got {direction!r}')


def follow_wall_direction(u_gtg, u_ao) -> str:
    """The sliding direction of (3.28)–(3.29): the one whose u_FW points along u_GTG.

    ⟨u_GTG, u_FW^cc⟩ > 0 → counter-clockwise, ⟨u_GTG, u_FW^c⟩ > 0 → clockwise (u_FW^c = −u_FW^cc,
    so exactly one holds unless both are zero; then clockwise).
    """
    return COUNTER_CLOCKWISE if float(np.dot(u_gtg, follow_wall(u_ao, COUNTER_CLOCKWISE))) > 0 else CLOCKWISE


def wall_following_vector(
    u_ao, clearance: float, direction: str, speed: float, distance: float, k_distance: float
) -> np.ndarray:
    """The sliding-mode input: the tangent of (3.26)/(3.27), scaled (δ) to ``speed``, plus a term
    that holds the clearance Δ = ``distance`` to the boundary (§3.1.2.2.4: "the FW mode maintains
    Δ"): k_distance·(clearance − Δ) along −û_AO, i.e. towards the wall when too far, away when too
    near. Without it the pure tangent spirals off a convex boundary."""
    norm = math.hypot(u_ao[0], u_ao[1])
    if norm == 0.0:
        return np.zeros(2)
    unit_ao = np.asarray(u_ao, dtype=float) / norm
    tangent = follow_wall(unit_ao, direction)
    correction = -k_distance * (clearance - distance) * unit_ao
    u = tangent + correction
    return speed * u / math.hypot(u[0], u[1])


def enough_progress(position, goal, distance_at_switch: float, margin: float = 0.0) -> bool:
    """‖x − x_g‖ < d_τs (3.30), d_τs = ‖x(τ_s) − x_g‖ (3.31); ``margin`` demands strictly more."""
    return math.hypot(position[0] - goal[0], position[1] - goal[1]) < distance_at_switch - margin


def path_clear(position, goal, points, half_width: float, look: float) -> bool:
    """No obstacle point in the strip of ``half_width`` either side of the straight line to the goal,
    over the first ``look`` metres of it: the "clear shot" taken literally, a line of sight wide
    enough for the footprint."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    direction = np.asarray(goal, dtype=float) - np.asarray(position, dtype=float)
    length = math.hypot(direction[0], direction[1])
    if len(points) == 0 or length < 1e-9:
        return True
    direction /= length
    e = points - np.asarray(position, dtype=float)
    along = e @ direction
    across = np.abs(e[:, 0] * direction[1] - e[:, 1] * direction[0])
    return not bool(np.any((along > 0.0) & (along < min(look, length)) & (across < half_width)))


def clear_shot(u_ao, u_gtg) -> bool:
    """⟨u_AO, u_GTG⟩ > 0 (3.32): the goal lies away from the obstacle."""
    return float(np.dot(u_ao, u_gtg)) > 0.0

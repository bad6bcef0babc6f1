"""The navigator: range readings and odometry in, (v, ω) and the mode out (§3.1.2.2, Figure 3.12).

One :meth:`Navigator.update` per control period: obstacle points from the readings
(:mod:`.obstacles`), the behaviour vectors on the point-mass model (:mod:`.planning`), the guards and
the switch (:mod:`.automaton`), the active mode's u_m, and its tracking by the unicycle
(:mod:`.tracking`) within the robot's speed limits. No ROS, no simulator: the node and the
scenario runner both drive this class.

Where the dissertation leaves a choice open, or its plain rule fails on a unicycle with ten
narrow-beam sensors, this implementation adds (each a parameter, each exercised by the tests):

* obstacle points are remembered for ``obstacle_memory`` s (odometry frame), so a corner stays
  known after the sensor that saw it has turned away;
* follow-wall rotates the u_AO of the *nearest* boundary and holds the distance Δ with a radial
  term (:func:`.planning.wall_following_vector`);
* "clear shot" (3.32) also asks for a free strip along the straight line to the goal
  (:func:`.planning.path_clear`);
* re-entering follow-wall within ``direction_memory`` s keeps the previous direction, a loop round
  a boundary without progress reverses it, and a boundary out of sight for ``wall_lost_time``
  ends follow-wall — the Bug-algorithm safeguards against circling;
* in avoid-obstacle the part of u_GTG pointing into the obstacle is dropped before blending;
* a safety layer limits the closing speed on every known obstacle point
  (:func:`.tracking.approach_speed_limit`);
* a goal that cannot be reached is diagnosed, not circled for ever: after
  ``UNREACHABLE_AFTER_LOOPS`` circuits of the blocking boundary (back at the hit point, from
  farther than ``loop_excursion``; the loop closure reverses the direction in between, so one
  each way) without the best distance to the goal improving by ``progress_margin``, the
  navigator stops in mode ``unreachable`` with a reason (:attr:`Navigator.unreachable_reason`).
  A new goal leaves that mode.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from .automaton import FOLLOW_WALL, Events, Mode, NavigationAutomaton
from .geometry import rotate, saturate, wrap_angle
from .obstacles import ObstacleMemory, RangeGeometry, ReadingCounts
from .params import NavParams
from .planning import (
    CLOCKWISE,
    COUNTER_CLOCKWISE,
    avoid_obstacles,
    blend,
    clear_shot,
    path_clear,
    enough_progress,
    follow_wall_direction,
    go_to_goal,
    nearest_boundary,
    wall_following_vector,
)
from .tracking import approach_speed_limit, limit_twist, make_tracker

UNREACHABLE_AFTER_LOOPS = 2


@dataclass
class NavOutput:
    v: float
    omega: float
    mode: Mode
    switched: bool
    u: np.ndarray  # the planning input u_m of the active mode (zeros when not moving)
    clearance: float  # smallest footprint clearance to a known obstacle point [m]
    points: np.ndarray  # obstacle points used (world frame)
    counts: ReadingCounts  # kinds of readings in this update


class Navigator:
    """Go-to-goal / avoid-obstacle / follow-wall supervisor for one differential-drive robot."""

    def __init__(self, config, params: NavParams | None = None):
        self.config = config
        self.params = params if params is not None else NavParams()
        p = self.params
        self.geometry = RangeGeometry(config.sensors, p.sonar_trust_range or math.inf)
        self.memory = ObstacleMemory(self.geometry, p.obstacle_memory)
        heading_pid = {gain: getattr(p, f'heading_{gain}') for gain in ('kp', 'ki', 'kd', 'integral_limit')}
        self.tracker = make_tracker(
            p.tracking, **heading_pid, slow_when_turning=p.slow_when_turning, look_ahead=p.look_ahead
        )
        self.automaton = NavigationAutomaton(p.min_dwell)
        self.max_linear_speed = min(p.max_linear_speed or math.inf, config.max_linear_speed)
        self.max_angular_speed = min(p.max_angular_speed or math.inf, config.max_angular_speed)
        self.goal: tuple[float, float, float] | None = None
        self.distance_at_switch = math.inf
        self.time_in_mode: dict[str, float] = defaultdict(float)
        self._last_time: float | None = None
        self._last_seen: float | None = None
        self._switch_position = (math.inf, math.inf)
        self._excursion = 0.0
        self._last_direction: str | None = None
        self._left_wall_time = -math.inf
        self.unreachable_reason = ''
        self.loops_without_progress = 0
        self._best_distance = math.inf
        self._hit_point: tuple | None = None
        self._hit_best = math.inf
        self._hit_excursion = 0.0

    # ------------------------------------------------------------------ goal handling
    @property
    def mode(self) -> Mode:
        return self.automaton.mode

    def set_goal(self, goal, t: float):
        """A new goal (x, y, yaw) pre-empts the current one: restart in go-to-goal."""
        x, y, yaw = (float(v) for v in goal)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError(f'goal must be finite, got {goal!r}')
        self.goal = (x, y, yaw)
        self.tracker.reset()
        self.automaton.force(Mode.GO_TO_GOAL, t, 'new goal')
        self._last_seen = t
        self._last_direction = None
        self.distance_at_switch = math.inf
        self.unreachable_reason = ''
        self.loops_without_progress = 0
        self._best_distance = math.inf
        self._hit_point = None
        self._hit_best = math.inf
        self._hit_excursion = 0.0

    def _circuits(self, t: float, centre, p) -> bool:
        """Count circuits of the blocking boundary without progress; True once the goal is declared
        unreachable. The hit point H is where follow-wall began after the last progress; it is kept
        when follow-wall is interrupted (boundary lost at a corner, avoid-obstacle), so a circuit is
        a return to H from farther than ``loop_excursion``, whatever the modes on the way."""
        here = (centre[0], centre[1])
        if self._hit_point is None or self._best_distance < self._hit_best - p.progress_margin:
            self._hit_point, self._hit_best, self._hit_excursion = here, self._best_distance, 0.0
            self.loops_without_progress = 0
            return False
        away = math.hypot(here[0] - self._hit_point[0], here[1] - self._hit_point[1])
        self._hit_excursion = max(self._hit_excursion, away)
        if self._hit_excursion > p.loop_excursion and away < p.loop_radius:
            self.loops_without_progress += 1
            self._hit_excursion = 0.0
            if self.loops_without_progress >= UNREACHABLE_AFTER_LOOPS:
                self.declare_unreachable(
                    t,
                    f'goal unreachable: {self.loops_without_progress} circuits of the '
                    f'blocking boundary without getting closer than '
                    f'{self._best_distance:.2f} m',
                )
                return True
        return False

    def declare_unreachable(self, t: float, reason: str):
        """Give up on the current goal: mode ``unreachable`` with ``reason`` (kept until a new goal)."""
        self.unreachable_reason = reason
        self.automaton.force(Mode.UNREACHABLE, t, reason)
        self.tracker.reset()

    def cancel(self, t: float, reason: str = 'goal cancelled'):
        """Forget the goal and stop: mode ``idle``."""
        self.goal = None
        self.automaton.force(Mode.IDLE, t, reason)
        self.tracker.reset()

    def drop_goal(self):
        """Forget the goal but keep the mode (``stopped`` stays ``stopped``): :meth:`resume` then
        leads to ``idle``, so the robot does not drive on to a goal its requester has given up."""
        self.goal = None

    def stop(self, t: float, reason: str):
        """Stop (data timeout, fault); :meth:`resume` or a new goal leaves this mode."""
        self.automaton.force(Mode.STOPPED, t, reason)
        self.tracker.reset()

    def resume(self, t: float):
        if self.mode == Mode.STOPPED:
            self.automaton.force(Mode.GO_TO_GOAL if self.goal is not None else Mode.IDLE, t, 'data back')

    @property
    def reached(self) -> bool:
        return self.mode == Mode.AT_GOAL

    # ------------------------------------------------------------------ the control step
    def update(self, t: float, pose, readings) -> NavOutput:
        """One control step at time ``t`` with odometry ``pose`` = (x, y, φ) and the range readings
        (array in sensor order or mapping frame_id → range)."""
        p = self.params
        t = float(t)
        dt = 0.0 if self._last_time is None else max(t - self._last_time, 0.0)
        self._last_time = t
        self.time_in_mode[self.mode.value] += dt

        counts = self.memory.update(t, pose, readings)
        points = self.memory.points
        zero = np.zeros(2)
        if self.goal is None or self.mode in (Mode.IDLE, Mode.STOPPED, Mode.UNREACHABLE):
            return NavOutput(0.0, 0.0, self.mode, False, zero, math.inf, points, counts)

        centre = (float(pose[0]), float(pose[1]))
        point = self.tracker.control_point(pose)
        goal_xy = self.goal[:2]
        distance = math.hypot(goal_xy[0] - point[0], goal_xy[1] - point[1])
        self._best_distance = min(self._best_distance, distance)
        u_gtg = go_to_goal(point, goal_xy, p.cruise_speed, p.gtg_shape)
        u_ao, clearance = avoid_obstacles(
            centre, points, p.ao_gain, p.ao_epsilon, self.config.footprint_radius, p.ao_influence
        )
        sees_obstacle = bool(np.any(u_ao))
        if clearance <= p.wall_influence or self._last_seen is None:
            self._last_seen = t
        heading_error = wrap_angle(self.goal[2] - pose[2])
        prefer_ccw = follow_wall_direction(u_gtg, u_ao) == COUNTER_CLOCKWISE  # (3.28)–(3.29)
        if self._last_direction is not None and t - self._left_wall_time < p.direction_memory:
            # back at a boundary soon after leaving one: keep sliding the same way, or the robot
            # turns back at the end of a wall where (3.28) and (3.29) change sign
            prefer_ccw = self._last_direction == COUNTER_CLOCKWISE
        events = Events(
            at_goal_position=distance < p.position_tolerance,
            left_goal=distance > 2.0 * p.position_tolerance,
            heading_aligned=abs(heading_error) < p.heading_tolerance,
            unsafe=clearance < p.unsafe_distance,
            safe=clearance > p.unsafe_distance + p.safe_hysteresis,
            at_obstacle=clearance < p.wall_distance,
            clear_shot=((not sees_obstacle) or clear_shot(u_ao, u_gtg))
            and path_clear(
                centre, goal_xy, points, self.config.footprint_radius + p.unsafe_distance, p.clear_shot_look
            ),
            progress=enough_progress(point, goal_xy, self.distance_at_switch, p.progress_margin),
            prefer_ccw=prefer_ccw,
            wall_lost=t - self._last_seen > p.wall_lost_time,
            loop_closed=self._excursion > p.loop_excursion
            and math.hypot(centre[0] - self._switch_position[0], centre[1] - self._switch_position[1]) < p.loop_radius,
        )
        previous = self.mode
        switched = self.automaton.step(t, events)
        mode = self.mode
        if mode in FOLLOW_WALL and self._circuits(t, centre, p):
            return NavOutput(0.0, 0.0, self.mode, True, zero, clearance, points, counts)
        if switched:
            self.tracker.reset()
            if previous in FOLLOW_WALL and mode not in FOLLOW_WALL:
                self._left_wall_time = t
                self._last_direction = COUNTER_CLOCKWISE if previous == Mode.FOLLOW_WALL_CCW else CLOCKWISE
            if mode in FOLLOW_WALL:
                self.distance_at_switch = distance  # d_τs (3.31)
                self._switch_position = centre  # x(τ_s)
                self._excursion = 0.0
        elif mode in FOLLOW_WALL:
            self._excursion = max(
                self._excursion, math.hypot(centre[0] - self._switch_position[0], centre[1] - self._switch_position[1])
            )

        if mode == Mode.ALIGN_HEADING:
            omega = saturate(p.align_gain * heading_error, self.max_angular_speed)
            return NavOutput(0.0, omega, mode, switched, zero, clearance, points, counts)
        if mode not in (Mode.GO_TO_GOAL, Mode.AVOID_OBSTACLE) and mode not in FOLLOW_WALL:
            return NavOutput(0.0, 0.0, mode, switched, zero, clearance, points, counts)

        if mode == Mode.GO_TO_GOAL:
            u = u_gtg
        elif mode == Mode.AVOID_OBSTACLE:
            # (3.23)–(3.24), with the part of u_GTG that points into the obstacle removed: otherwise
            # the blend has a zero where α u_GTG = −(1 − α) u_AO, and the unicycle turns back and forth
            # through 180° about it instead of sliding off along the boundary
            norm = math.hypot(u_ao[0], u_ao[1])
            away = u_ao / norm if norm > 0 else zero
            towards = min(float(np.dot(u_gtg, away)), 0.0)
            u = blend(u_gtg - towards * away, u_ao, clearance, p.blend_beta)
        else:
            direction = COUNTER_CLOCKWISE if mode == Mode.FOLLOW_WALL_CCW else CLOCKWISE
            near = (
                points[
                    np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1])
                    <= self.config.footprint_radius + p.wall_influence
                ]
                if len(points)
                else points
            )
            if len(near):
                normal, nearest = nearest_boundary(centre, near, self.config.footprint_radius, p.wall_band)
                u = wall_following_vector(
                    normal, nearest, direction, p.wall_speed, p.wall_distance, p.wall_distance_gain
                )
            else:
                # the boundary went out of sight (past a corner): arc towards the side it was on
                turn = math.pi / 3 if direction == COUNTER_CLOCKWISE else -math.pi / 3
                u = rotate((p.wall_speed * math.cos(pose[2]), p.wall_speed * math.sin(pose[2])), turn)
        v, omega = self.tracker.track(u, pose, dt)
        v = approach_speed_limit(pose, v, points, self.config.footprint_radius, p.stop_clearance, p.approach_gain)
        v, omega = limit_twist(
            v,
            omega,
            self.max_linear_speed,
            self.max_angular_speed,
            self.config.max_wheel_speed,
            self.config.wheel_separation,
        )
        return NavOutput(v, omega, mode, switched, np.asarray(u, dtype=float), clearance, points, counts)

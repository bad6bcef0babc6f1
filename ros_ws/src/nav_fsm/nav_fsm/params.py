"""The navigator's parameters (gains, distances, tolerances, tracking method), one dataclass with
ranges, shared by the core, the scenario files (``gains:``) and the node's parameter descriptors."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .tracking import TRACKING_METHODS

# name → (description, low, high); the defaults live in NavParams
PARAMETER_INFO = {
    'cruise_speed': ('a of Figure 3.9a: the planning speed ‖u_GTG‖ far from the goal [m/s]', 0.0, 5.0),
    'gtg_shape': ('b of Figure 3.9a: ‖u_GTG‖ = a(1 − exp(−b‖e‖)); a·b is the gain at the goal [1/m]', 1e-3, 100.0),
    'ao_gain': ('c of Figure 3.9b: ‖u_AO‖ = c/(Δ² + ε) [m³/s]', 0.0, 10.0),
    'ao_epsilon': ('ε of Figure 3.9b [m²]', 1e-6, 10.0),
    'ao_influence': ('obstacle points farther than this from the footprint are ignored by u_AO [m]', 0.0, 10.0),
    'blend_beta': ('β of the blending function α(Δ) = 1 − exp(−βΔ) (3.24) [1/m]', 0.0, 1000.0),
    'unsafe_distance': ('footprint clearance below which the robot avoids the obstacle [m]', 0.0, 2.0),
    'safe_hysteresis': ('clearance above unsafe_distance needed to leave avoid-obstacle [m]', 0.0, 2.0),
    'wall_distance': ('Δ: clearance at which go-to-goal becomes follow-wall and that follow-wall holds [m]', 0.0, 2.0),
    'wall_band': ('follow-wall: points within this of the nearest one form the followed boundary [m]', 0.0, 2.0),
    'wall_lost_time': ('follow-wall ends when no boundary has been in sight for this long [s]', 0.0, 60.0),
    'loop_excursion': ('follow-wall: a loop is closed after going this far from x(τ_s) ... [m]', 0.0, 100.0),
    'loop_radius': ('... and coming back within this of it; then the sliding direction reverses [m]', 0.0, 10.0),
    'wall_influence': ('follow-wall: only points within this of the footprint form the boundary [m]', 0.0, 5.0),
    'wall_speed': ('δ-scaled speed along the boundary in follow-wall [m/s]', 0.0, 5.0),
    'wall_distance_gain': ('gain of the distance-holding term of follow-wall [1/m]', 0.0, 100.0),
    'clear_shot_look': ('clear shot also needs the straight line to the goal free over this length [m]', 0.0, 10.0),
    'direction_memory': ('entering follow-wall within this time of leaving it keeps the old direction [s]', 0.0, 60.0),
    'progress_margin': ('"enough progress" (3.30) demands ‖x − x_g‖ < d_τs − this [m]', 0.0, 10.0),
    'min_dwell': ('Zeno guard: minimum time in a mode before a guarded switch [s]', 0.0, 10.0),
    'position_tolerance': ('goal position tolerance ε [m]', 1e-4, 10.0),
    'heading_tolerance': ('goal heading tolerance [rad]', 1e-4, math.pi),
    'align_gain': ('proportional gain of the final turn to the goal heading [1/s]', 0.0, 100.0),
    'tracking': ('how u_m is tracked: heading_pid (3.33)-(3.35) or look_ahead (3.36)-(3.38)', None, None),
    'heading_kp': ('K_P of the heading PID (3.34)', 0.0, 1000.0),
    'heading_ki': ('K_I of the heading PID (3.34)', 0.0, 1000.0),
    'heading_kd': ('K_D of the heading PID (3.34)', 0.0, 1000.0),
    'heading_integral_limit': ('anti-windup clamp on the heading-error integral [rad·s]', 1e-6, 1000.0),
    'slow_when_turning': ('heading PID: scale v by max(cos e, 0) (turn before driving)', None, None),
    'look_ahead': ('k of (3.36): distance of the tracked point ahead of the axle centre [m]', 1e-3, 2.0),
    'obstacle_memory': ('seconds obstacle points are remembered (0: current readings only) [s]', 0.0, 60.0),
    'sonar_trust_range': ('sonar echoes farther than this are not used as obstacle points; 0 = all [m]', 0.0, 10.0),
    'stop_clearance': ('safety layer: the footprint never closes in on a seen obstacle point below this [m]', 0.0, 1.0),
    'approach_gain': ('safety layer: closing speed ≤ approach_gain·(clearance − stop_clearance) [1/s]', 0.0, 100.0),
    'max_linear_speed': ('limit on |v| [m/s]; 0 = the robot configuration limit', 0.0, 10.0),
    'max_angular_speed': ('limit on |ω| [rad/s]; 0 = the robot configuration limit', 0.0, 50.0),
}


@dataclass
class NavParams:
    cruise_speed: float = 0.3
    gtg_shape: float = 4.0
    ao_gain: float = 0.02
    ao_epsilon: float = 0.05
    ao_influence: float = 0.6
    blend_beta: float = 10.0
    unsafe_distance: float = 0.08
    safe_hysteresis: float = 0.04
    wall_distance: float = 0.2
    wall_speed: float = 0.2
    wall_band: float = 0.1
    wall_influence: float = 0.4
    wall_lost_time: float = 1.0
    loop_excursion: float = 1.0
    loop_radius: float = 0.3
    wall_distance_gain: float = 5.0
    progress_margin: float = 0.05
    clear_shot_look: float = 0.6
    direction_memory: float = 5.0
    min_dwell: float = 0.3
    position_tolerance: float = 0.05
    heading_tolerance: float = 0.05
    align_gain: float = 2.0
    tracking: str = 'heading_pid'
    heading_kp: float = 5.0
    heading_ki: float = 0.01
    heading_kd: float = 0.1
    heading_integral_limit: float = 1.0
    slow_when_turning: bool = True
    look_ahead: float = 0.1
    obstacle_memory: float = 1.0
    sonar_trust_range: float = 1.0
    stop_clearance: float = 0.02
    approach_gain: float = 2.0
    max_linear_speed: float = 0.0
    max_angular_speed: float = 0.0

    def __post_init__(self):
        self.validate()

    def validate(self):
        for f in fields(self):
            value = getattr(self, f.name)
            _, low, high = PARAMETER_INFO[f.name]
            if f.name == 'tracking':
                if value not in TRACKING_METHODS:
                    raise ValueError(f'tracking must be one of {TRACKING_METHODS}, got {value!r}')
                continue
            if isinstance(f.default, bool):
                if not isinstance(value, bool):
                    raise ValueError(f'{f.name} must be true or false, got {value!r}')
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f'{f.name} must be a finite number, got {value!r}')
            assert low is not None and high is not None  # every numeric parameter has a range
            if not low <= value <= high:
                raise ValueError(f'{f.name} = {value} is outside [{low}, {high}]')
            setattr(self, f.name, float(value))
        if self.wall_distance <= self.unsafe_distance:
            raise ValueError(
                f'wall_distance ({self.wall_distance}) must exceed unsafe_distance ({self.unsafe_distance})'
            )

    @classmethod
    def from_dict(cls, overrides: dict | None, source: str = 'gains') -> 'NavParams':
        """Defaults with ``overrides`` applied; an unknown name is an error."""
        overrides = dict(overrides or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ValueError(f'{source}: unknown navigator parameter(s) {unknown}; known: {sorted(names)}')
        return cls(**overrides)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

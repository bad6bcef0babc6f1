"""The navigator's parameters (gains, distances, tolerances, tracking method), shared by the core,
the scenario files (``gains:``) and the node's parameter descriptors.

Each parameter is declared once, as a field of :class:`NavParams` carrying its default, its
description and its inclusive range; :data:`PARAMETER_INFO` (name → description, low, high) is
derived from those fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from .tracking import TRACKING_METHODS


def _parameter(default: Any, description: str, low: float | None = None, high: float | None = None) -> Any:
    """A :class:`NavParams` field: ``default`` with ``description`` and the inclusive range
    [``low``, ``high``] in its metadata (no range for the choice and the boolean parameters)."""
    return field(default=default, metadata={'description': description, 'low': low, 'high': high})


@dataclass
class NavParams:
    cruise_speed: float = _parameter(
        0.3, 'a of Figure 3.9a: the planning speed ‖u_GTG‖ far from the goal [m/s]', 0.0, 5.0
    )
    gtg_shape: float = _parameter(
        4.0, 'b of Figure 3.9a: ‖u_GTG‖ = a(1 − exp(−b‖e‖)); a·b is the gain at the goal [1/m]', 1e-3, 100.0
    )
    ao_gain: float = _parameter(0.02, 'c of Figure 3.9b: ‖u_AO‖ = c/(Δ² + ε) [m³/s]', 0.0, 10.0)
    ao_epsilon: float = _parameter(0.05, 'ε of Figure 3.9b [m²]', 1e-6, 10.0)
    ao_influence: float = _parameter(
        0.6, 'obstacle points farther than this from the footprint are ignored by u_AO [m]', 0.0, 10.0
    )
    blend_beta: float = _parameter(10.0, 'β of the blending function α(Δ) = 1 − exp(−βΔ) (3.24) [1/m]', 0.0, 1000.0)
    unsafe_distance: float = _parameter(
        0.08, 'footprint clearance below which the robot avoids the obstacle [m]', 0.0, 2.0
    )
    safe_hysteresis: float = _parameter(
        0.04, 'clearance above unsafe_distance needed to leave avoid-obstacle [m]', 0.0, 2.0
    )
    wall_distance: float = _parameter(
        0.2, 'Δ: clearance at which go-to-goal becomes follow-wall and that follow-wall holds [m]', 0.0, 2.0
    )
    wall_speed: float = _parameter(0.2, 'δ-scaled speed along the boundary in follow-wall [m/s]', 0.0, 5.0)
    wall_band: float = _parameter(
        0.1, 'follow-wall: points within this of the nearest one form the followed boundary [m]', 0.0, 2.0
    )
    wall_influence: float = _parameter(
        0.4, 'follow-wall: only points within this of the footprint form the boundary [m]', 0.0, 5.0
    )
    wall_lost_time: float = _parameter(
        1.0, 'follow-wall ends when no boundary has been in sight for this long [s]', 0.0, 60.0
    )
    loop_excursion: float = _parameter(
        1.0, 'follow-wall: a loop is closed after going this far from x(τ_s) ... [m]', 0.0, 100.0
    )
    loop_radius: float = _parameter(
        0.3, '... and coming back within this of it; then the sliding direction reverses [m]', 0.0, 10.0
    )
    wall_distance_gain: float = _parameter(5.0, 'gain of the distance-holding term of follow-wall [1/m]', 0.0, 100.0)
    progress_margin: float = _parameter(0.05, '"enough progress" (3.30) demands ‖x − x_g‖ < d_τs − this [m]', 0.0, 10.0)
    clear_shot_look: float = _parameter(
        0.6, 'clear shot also needs the straight line to the goal free over this length [m]', 0.0, 10.0
    )
    direction_memory: float = _parameter(
        5.0, 'entering follow-wall within this time of leaving it keeps the old direction [s]', 0.0, 60.0
    )
    min_dwell: float = _parameter(0.3, 'Zeno guard: minimum time in a mode before a guarded switch [s]', 0.0, 10.0)
    position_tolerance: float = _parameter(0.05, 'goal position tolerance ε [m]', 1e-4, 10.0)
    heading_tolerance: float = _parameter(0.05, 'goal heading tolerance [rad]', 1e-4, math.pi)
    align_gain: float = _parameter(2.0, 'proportional gain of the final turn to the goal heading [1/s]', 0.0, 100.0)
    tracking: str = _parameter(
        'heading_pid', 'how u_m is tracked: heading_pid (3.33)-(3.35) or look_ahead (3.36)-(3.38)'
    )
    heading_kp: float = _parameter(5.0, 'K_P of the heading PID (3.34)', 0.0, 1000.0)
    heading_ki: float = _parameter(0.01, 'K_I of the heading PID (3.34)', 0.0, 1000.0)
    heading_kd: float = _parameter(0.1, 'K_D of the heading PID (3.34)', 0.0, 1000.0)
    heading_integral_limit: float = _parameter(
        1.0, 'anti-windup clamp on the heading-error integral [rad·s]', 1e-6, 1000.0
    )
    slow_when_turning: bool = _parameter(True, 'heading PID: scale v by max(cos e, 0) (turn before driving)')
    look_ahead: float = _parameter(
        0.1, 'k of (3.36): distance of the tracked point ahead of the axle centre [m]', 1e-3, 2.0
    )
    obstacle_memory: float = _parameter(
        1.0, 'seconds obstacle points are remembered (0: current readings only) [s]', 0.0, 60.0
    )
    sonar_trust_range: float = _parameter(
        1.0, 'sonar echoes farther than this are not used as obstacle points; 0 = all [m]', 0.0, 10.0
    )
    stop_clearance: float = _parameter(
        0.02, 'safety layer: the footprint never closes in on a seen obstacle point below this [m]', 0.0, 1.0
    )
    approach_gain: float = _parameter(
        2.0, 'safety layer: closing speed ≤ approach_gain·(clearance − stop_clearance) [1/s]', 0.0, 100.0
    )
    max_linear_speed: float = _parameter(0.0, 'limit on |v| [m/s]; 0 = the robot configuration limit', 0.0, 10.0)
    max_angular_speed: float = _parameter(0.0, 'limit on |ω| [rad/s]; 0 = the robot configuration limit', 0.0, 50.0)

    def __post_init__(self):
        self.validate()

    def validate(self):
        for f in fields(self):
            value = getattr(self, f.name)
            low, high = f.metadata['low'], f.metadata['high']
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


# name → (description, low, high), in the field order of NavParams
PARAMETER_INFO: dict[str, tuple[str, float | None, float | None]] = {
    f.name: (f.metadata['description'], f.metadata['low'], f.metadata['high']) for f in fields(NavParams)
}

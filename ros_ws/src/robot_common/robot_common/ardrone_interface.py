"""The AR.Drone pair's one interface: ``ardrone_driver_node`` and ``quad_sim_node`` are built from it.

A user's code must not notice which of the two runs, so everything a client sees is defined here
once, without ROS imports:

* :data:`TOPICS` and :data:`SERVICES` (``robot_common.parameters.TopicSpec``) — names (relative to
  the node's namespace), types, direction, the QoS profile by name (``robot_common.qos``); the
  frame id each message carries is :data:`FRAMES`;
* :data:`SHARED_PARAMETERS` (``ParamSpec``) — the parameters both nodes declare, with the same
  names, defaults, ranges and meanings (ardrone_autonomy's names); each node's ``NodeSpec`` is
  this table plus its own parameters (:func:`node_spec`).

These tables are data: ``node_specs/ardrone_pair.yaml`` of this package (schema in the README),
loaded once here, so the driver and the simulator are built from the same file.
* :class:`FlightState` — the flight state, one enum whose values are the constants of
  ``adaptive_nav_interfaces/msg/FlightState`` (the AR.Drone 2.0 major control states);
* the ``cmd_vel`` semantics (:func:`command_from_twist`): ardrone_autonomy's by default, SI on request.

**cmd_vel** (ardrone_autonomy ``teleop_twist.cpp``; the drone's PCMD, docs/protocols/ardrone2.md §2.5):

========================  ====================================  ========================================
component                 ``cmd_vel_units: normalized`` (default)  ``cmd_vel_units: si``
========================  ====================================  ========================================
linear.x (forward)        fraction of ``euler_angle_max``         forward tilt (nose down) [rad]
linear.y (left)           fraction of ``euler_angle_max``         left tilt (roll left) [rad]
linear.z (up)             fraction of ``control_vz_max``          vertical speed [m/s]
angular.z (CCW)           fraction of ``control_yaw``             yaw rate [rad/s]
angular.x, angular.y      non-zero: no auto-hover                 the same
========================  ====================================  ========================================

Both modes map onto the same fractions f ∈ [-1, 1] of the drone's limits (SI: f = value / limit);
a component beyond its limit (|f| > 1) is clipped to ±1 and the message is counted
(``cmd_vel_clipped`` in /diagnostics) — never silently. All six components zero ⇒ auto-hover
(PCMD flag bit 0 clear); a non-finite component is rejected (the drone hovers).
The drone's tilt is an attitude command, so linear.x/y are not velocities in either mode.

**A controller on the pair** (altitude_control's) that computes a vertical speed u [m/s] reads the
same two parameter names, ``cmd_vel_units`` and ``control_vz_max`` (m/s, default 0.7), so that one
launch argument sets both ends, and publishes

* ``normalized``: ``linear.z = u / control_vz_max``, saturated by the controller itself at ±1;
* ``si``: ``linear.z = u``, saturated at ±``control_vz_max``;

with ``angular.x`` non-zero (0.01) to keep the drone out of auto-hover at u = 0. Either way the
drone never clips it (``cmd_vel_clipped`` stays 0) and the controller reports its saturation.

**Limits in ardrone_autonomy's units.** ardrone_autonomy's launch files give ``control_vz_max`` in
mm/s and ``altitude_max``/``altitude_min`` in mm (the SDK's units); this project's parameters are
SI (m/s, m). :func:`limit_in_si` accepts both: the two ranges do not overlap, so a copied
ardrone_autonomy value (``control_vz_max: 700``) is read in mm/s, converted and reported; a value in
neither range is refused with a line that names both units. ``navdata_demo`` is ardrone_autonomy's
integer 1/0; :func:`accept_bool_navdata_demo` also lets this project's ``true``/``false`` through.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

from robot_common.parameters import NodeSpec, TopicSpec, load_spec_table

PAIR = load_spec_table('robot_common', 'ardrone_pair')
"""The pair's one table (``node_specs/ardrone_pair.yaml``): shared parameters, endpoints, frames."""

# ---------------------------------------------------------------------------------------- states


class FlightState(enum.IntEnum):
    """Flight state = ``adaptive_nav_interfaces/msg/FlightState`` constants (0-9: the AR.Drone 2.0
    major control states, navdata ``ctrl_state >> 16``, as ardrone_autonomy's ``Navdata.state``;
    10: the emergency bit of the drone state word)."""

    UNKNOWN = 0
    INITED = 1
    LANDED = 2
    FLYING = 3
    HOVERING = 4
    TEST = 5
    TAKING_OFF = 6
    GOTO_FIX_POINT = 7
    LANDING = 8
    LOOPING = 9
    EMERGENCY = 10

    @property
    def label(self) -> str:
        """The message's ``label``: the name in lower case (``taking_off``)."""
        return self.name.lower()

    @property
    def airborne(self) -> bool:
        """True for the states in which the motors lift the drone."""
        return self in AIRBORNE

    def navdata_code(self) -> int:
        """ardrone_autonomy's ``Navdata.state`` (0-9) for this state: emergency is not a control
        state; an emulated drone in emergency reports landed (motors off)."""
        return int(FlightState.LANDED if self is FlightState.EMERGENCY else self)


AIRBORNE = frozenset(
    {
        FlightState.FLYING,
        FlightState.HOVERING,
        FlightState.TAKING_OFF,
        FlightState.GOTO_FIX_POINT,
        FlightState.LANDING,
        FlightState.LOOPING,
    }
)


class FlightCommand(enum.Enum):
    """Commands whose receipt is reported in ``FlightState.last_command`` / ``commands_received``."""

    TAKEOFF = 'takeoff'
    LAND = 'land'
    RESET = 'reset'


# ---------------------------------------------------------------------------------------- cmd_vel

CMD_VEL_UNITS: tuple[str, ...] = PAIR['cmd_vel_units'].choices
HOVER_EPSILON = 1e-6


@dataclass(frozen=True)
class DroneLimits:
    """The drone's command limits in SI units (the SDK's ``control:`` keys)."""

    euler_angle_max: float = PAIR['euler_angle_max'].default  # type: ignore[assignment]  # rad
    control_vz_max: float = PAIR['control_vz_max'].default  # type: ignore[assignment]  # m/s
    control_yaw: float = PAIR['control_yaw'].default  # type: ignore[assignment]  # rad/s


@dataclass(frozen=True)
class MotionCommand:
    """A drone motion command as fractions of the limits, REP 103 signs (forward, left, up, CCW).

    ``hover`` = auto-hover (the fractions are then zero); ``clipped`` names the components that were
    beyond their limit and were clipped to ±1.
    """

    hover: bool
    forward: float = 0.0
    left: float = 0.0
    up: float = 0.0
    yaw: float = 0.0
    clipped: tuple[str, ...] = ()

    def physical(self, limits: DroneLimits) -> tuple[float, float, float, float]:
        """(forward tilt rad, left tilt rad, climb m/s, CCW yaw rate rad/s) under ``limits``."""
        return (
            self.forward * limits.euler_angle_max,
            self.left * limits.euler_angle_max,
            self.up * limits.control_vz_max,
            self.yaw * limits.control_yaw,
        )


def command_from_twist(linear: Any, angular: Any, units: str, limits: DroneLimits) -> MotionCommand:
    """The motion command of one ``cmd_vel`` (any objects with x, y, z) in ``units``.

    Returns a :class:`MotionCommand` (module docstring table). Raises ValueError for a non-finite
    component or unknown ``units``.
    """
    components = (linear.x, linear.y, linear.z, angular.x, angular.y, angular.z)
    if not all(math.isfinite(c) for c in components):
        raise ValueError(f'cmd_vel has a non-finite component: {components}')
    if units not in CMD_VEL_UNITS:
        raise ValueError(f'cmd_vel_units must be one of {CMD_VEL_UNITS}, got {units!r}')
    if all(abs(c) < HOVER_EPSILON for c in components):
        return MotionCommand(hover=True)
    if units == 'si':
        scale = (limits.euler_angle_max, limits.euler_angle_max, limits.control_vz_max, limits.control_yaw)
    else:
        scale = (1.0, 1.0, 1.0, 1.0)
    names = ('linear.x', 'linear.y', 'linear.z', 'angular.z')
    fractions, clipped = [], []
    for name, value, limit in zip(names, (linear.x, linear.y, linear.z, angular.z), scale, strict=True):
        fraction = value / limit
        if abs(fraction) > 1.0 + 1e-9:
            clipped.append(name)
            fraction = math.copysign(1.0, fraction)
        fractions.append(fraction)
    forward, left, up, yaw = fractions
    return MotionCommand(False, forward, left, up, yaw, clipped=tuple(clipped))


# ------------------------------------------------------------------ limits in ardrone_autonomy units


class LimitUnit(NamedTuple):
    si_unit: str
    si_range: tuple[float, float]
    sdk_unit: str
    sdk_scale: float  # SDK value = SI value * sdk_scale


ARDRONE_UNIT_LIMITS: dict[str, LimitUnit] = {
    'control_vz_max': LimitUnit('m/s', (0.2, 2.0), 'mm/s', 1000.0),
    'altitude_max': LimitUnit('m', (0.5, 100.0), 'mm', 1000.0),
    'altitude_min': LimitUnit('m', (0.05, 10.0), 'mm', 1000.0),
}


def limit_in_si(name: str, value: float) -> tuple[float, str]:
    """``value`` of the limit parameter ``name`` in SI units, and a note ('' if it was SI).

    A value inside the SI range is SI; one inside the SDK range (ardrone_autonomy's launch files:
    ``control_vz_max`` in mm/s, ``altitude_max``/``altitude_min`` in mm) is converted and the note
    says so. Raises ValueError naming both units for a value in neither range.
    """
    spec = ARDRONE_UNIT_LIMITS[name]
    low, high = spec.si_range
    value = float(value)
    if math.isfinite(value) and low <= value <= high:
        return value, ''
    if math.isfinite(value) and low * spec.sdk_scale <= value <= high * spec.sdk_scale:
        si = value / spec.sdk_scale
        return si, f'{name} {value:g} read as ardrone_autonomy\'s {spec.sdk_unit} = {si:g} {spec.si_unit}'
    raise ValueError(
        f'{name} {value:g} is out of range: give {spec.si_unit} in [{low:g}, {high:g}] or, as '
        f'ardrone_autonomy does, {spec.sdk_unit} in [{low * spec.sdk_scale:g}, '
        f'{high * spec.sdk_scale:g}]'
    )


def accept_bool_navdata_demo(node: Any) -> None:
    """Turn a boolean ``navdata_demo`` override (``-p navdata_demo:=true``, YAML ``true``) into
    ardrone_autonomy's integer 1/0 before the node's spec declares the integer parameter (rclpy
    would refuse the type). The spec's own integer-for-double conversion works the same way."""
    from rclpy.parameter import Parameter

    overrides = getattr(node, '_parameter_overrides', {})
    override = overrides.get('navdata_demo')
    if override is not None and isinstance(override.value, bool):
        overrides['navdata_demo'] = Parameter('navdata_demo', value=int(override.value))


def navdata_demo_flag(value: Any) -> bool:
    """ardrone_autonomy's ``navdata_demo`` (numeric 1 = 15 Hz demo, 0 = 200 Hz full) or a bool;
    raises ValueError for anything else."""
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ('0', '1', 'true', 'false'):
        return value.strip().lower() in ('1', 'true')
    raise ValueError(
        f'navdata_demo must be 1 (demo navdata, 15 Hz) or 0 (full navdata, 200 Hz) '
        f'as in ardrone_autonomy, or true/false; got {value!r}'
    )


# ---------------------------------------------------------------------------------------- the table

# The frame id each topic's messages carry (before frame_prefix); odom's child is BASE_FRAME.
FRAMES: dict[str, str] = PAIR.frames
BASE_FRAME = FRAMES['imu']
ODOM_FRAME = FRAMES['odom']
SONAR_FRAME = FRAMES['sonar_height']
TOPICS: tuple[TopicSpec, ...] = tuple(t for t in PAIR.topics if t.direction != 'service')
SERVICES: tuple[TopicSpec, ...] = tuple(t for t in PAIR.topics if t.direction == 'service')
SHARED_PARAMETERS = PAIR.parameters


def node_spec(own: NodeSpec) -> NodeSpec:
    """The NodeSpec of one node of the pair: :data:`SHARED_PARAMETERS` then ``own``'s parameters;
    :data:`TOPICS` and :data:`SERVICES` then ``own``'s endpoints."""
    return own.extended(before=SHARED_PARAMETERS, topics_before=TOPICS + SERVICES)


SHARED_PARAMETER_NAMES = tuple(p.name for p in SHARED_PARAMETERS)


def shared_default(name: str) -> Any:
    """The shared default of parameter ``name``; raises KeyError for a name not in the table."""
    for parameter in SHARED_PARAMETERS:
        if parameter.name == name:
            return parameter.default
    raise KeyError(name)


def topic(name: str) -> TopicSpec:
    """The table's entry for topic ``name``; raises KeyError."""
    for entry in TOPICS:
        if entry.name == name:
            return entry
    raise KeyError(name)


def limits_from_parameters(values: dict[str, Any]) -> tuple[DroneLimits, list[str]]:
    """The :class:`DroneLimits` of a node's parameter values (``limit_in_si`` applied) and the
    unit notes to log. Raises ValueError (one line) for a value in neither unit's range."""
    vz, note = limit_in_si('control_vz_max', values['control_vz_max'])
    notes = [note] if note else []
    return DroneLimits(
        euler_angle_max=float(values['euler_angle_max']), control_vz_max=vz, control_yaw=float(values['control_yaw'])
    ), notes


def altitude_limits(values: dict[str, Any]) -> tuple[float, float, list[str]]:
    """(altitude_min m, altitude_max m, notes) from the parameters; raises ValueError when either is
    out of range or min >= max."""
    low, note_low = limit_in_si('altitude_min', values['altitude_min'])
    high, note_high = limit_in_si('altitude_max', values['altitude_max'])
    if low >= high:
        raise ValueError(f'altitude_min ({low:g} m) must be below altitude_max ({high:g} m)')
    return low, high, [n for n in (note_low, note_high) if n]


# ---------------------------------------------------------------------------------------- navdata

G = 9.80665
MOTOR_PWM_FULL_SPEED = 1100.0  # rad/s of a rotor at PWM 255 (the emulator's scale)


def navdata_fields(
    battery_percent: float,
    state: FlightState,
    euler: Any,
    altitude: float,
    body_velocity: Any,
    climb_rate: float,
    specific_force: Any,
    rotor_speeds: Any,
    time_s: float,
) -> dict:
    """``adaptive_nav_interfaces/msg/Navdata`` fields from SI quantities (REP 103), in
    ardrone_autonomy's units: battery [%], state (0-9), rot_x/y/z = roll, pitch (nose down +),
    yaw (CCW +) [deg], altd [mm], vx/vy [mm/s] body (forward, left), vz [mm/s] climb rate,
    ax/ay/az [g] (specific force, +1 g on z at rest), motor1-4 PWM 0-255, tm [us].

    The same values the emulated drone's navdata gives the driver (ardrone_driver.drone_protocol),
    so ``navdata`` of quad_sim_node and of the driver agree. Returns a dict; never raises for finite
    inputs (non-finite values become NaN / 0).
    """

    def finite(value: float, default: float = math.nan) -> float:
        value = float(value)
        return value if math.isfinite(value) else default

    roll, pitch, yaw = (finite(a) for a in euler)
    yaw = math.atan2(math.sin(yaw), math.cos(yaw)) if math.isfinite(yaw) else yaw
    fields: dict = {
        'battery_percent': finite(battery_percent, 0.0),
        'state': state.navdata_code(),
        'rot_x': math.degrees(roll),
        'rot_y': math.degrees(pitch),
        'rot_z': math.degrees(yaw),
        'altd': int(round(max(0.0, finite(altitude, 0.0)) * 1000.0)),
        'vx': finite(body_velocity[0]) * 1000.0,
        'vy': finite(body_velocity[1]) * 1000.0,
        'vz': finite(climb_rate) * 1000.0,
        'ax': finite(specific_force[0]) / G,
        'ay': finite(specific_force[1]) / G,
        'az': finite(specific_force[2]) / G,
        'tm': float(int(max(0.0, finite(time_s, 0.0)) * 1e6)),
    }
    for i, omega in enumerate(rotor_speeds):
        fields[f'motor{i + 1}'] = int(max(0, min(255, round(finite(omega, 0.0) / MOTOR_PWM_FULL_SPEED * 255))))
    return fields


def log_service_outcome(logger: Any, service: str, refused: str | None, done: str = 'done') -> bool:
    """Log a service request's outcome (refused at WARN with the reason, else ``done`` at INFO).

    Returns True if it was carried out: the ``result`` / ``success`` of the response.
    """
    if refused:
        logger.warning(f'{service} refused: {refused}')
    else:
        logger.info(f'{service} {done}')
    return refused is None

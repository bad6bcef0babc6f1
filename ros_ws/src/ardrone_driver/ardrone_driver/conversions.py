"""Unit and frame conversions between the drone's wire values and ROS conventions (REP 103).

Drone frame: x forward, y right, z down; navdata angles in millidegrees (theta = pitch, nose up
positive; phi = roll; psi = yaw, clockwise positive), altitude in mm, velocities in mm/s
(docs/protocols/ardrone2.md §3.5). ROS: x forward, y left, z up, yaw counter-clockwise.
ardrone_autonomy's mapping is reproduced: rotX = phi, rotY = -theta, rotZ = -psi, vy and vz negated,
IMU y/z axes negated (docs/architecture.md §3.3).

cmd_vel (ardrone_autonomy semantics, docs/architecture.md §3): linear.x/y are fractions of the maximum tilt,
linear.z is a vertical speed in m/s (a fraction of ``control_vz_max``), angular.z a yaw rate in
rad/s (a fraction of ``control_yaw``); roll = -linear.y, pitch = -linear.x, gaz = +linear.z,
yaw = -angular.z, each clamped to [-1, 1]; all six components zero ⇒ auto-hover (PCMD flag 0);
angular.x/y non-zero only prevents auto-hover.
"""

from __future__ import annotations

import enum
import math
from typing import Any
from dataclasses import dataclass

from .navdata import ControlState, DroneState, Navdata
from robot_common.angles import quaternion_from_euler  # noqa: F401 (re-exported)

G = 9.80665
HOVER_EPSILON = 1e-6



class FlightState(enum.StrEnum):
    """The drone's reported flight state, as published on ``state`` (ardrone_autonomy names)."""

    UNKNOWN = 'unknown'
    INIT = 'init'
    LANDED = 'landed'
    TAKING_OFF = 'taking_off'
    HOVERING = 'hovering'
    FLYING = 'flying'
    LANDING = 'landing'
    LOOPING = 'looping'
    TEST = 'test'
    EMERGENCY = 'emergency'


FLIGHT_STATES = {
    ControlState.DEFAULT: FlightState.UNKNOWN, ControlState.INIT: FlightState.INIT,
    ControlState.LANDED: FlightState.LANDED, ControlState.FLYING: FlightState.FLYING,
    ControlState.HOVERING: FlightState.HOVERING, ControlState.TEST: FlightState.TEST,
    ControlState.TRANS_TAKEOFF: FlightState.TAKING_OFF, ControlState.TRANS_GOTOFIX: FlightState.FLYING,
    ControlState.TRANS_LANDING: FlightState.LANDING, ControlState.TRANS_LOOPING: FlightState.LOOPING,
}
# The reverse, for the emulator (quad_sim's DroneSimulator.flight_state names).
CONTROL_STATES = {
    'landed': ControlState.LANDED, 'taking_off': ControlState.TRANS_TAKEOFF,
    'hovering': ControlState.HOVERING, 'flying': ControlState.FLYING,
    'landing': ControlState.TRANS_LANDING, 'emergency': ControlState.LANDED,
}


@dataclass(frozen=True)
class MotionCommand:
    hover: bool
    roll: float = 0.0
    pitch: float = 0.0
    gaz: float = 0.0
    yaw: float = 0.0


def _clamp(value: float) -> float:
    return min(1.0, max(-1.0, value))


def twist_to_pcmd(linear: Any, angular: Any, control_vz_max: float, control_yaw: float) -> MotionCommand:
    """Map a Twist (any object with x, y, z) to a PCMD; raises ValueError on NaN/Inf."""
    components = (linear.x, linear.y, linear.z, angular.x, angular.y, angular.z)
    if not all(math.isfinite(c) for c in components):
        raise ValueError(f'cmd_vel has a non-finite component: {components}')
    if all(abs(c) < HOVER_EPSILON for c in components):
        return MotionCommand(hover=True)
    return MotionCommand(
        hover=False,
        roll=_clamp(-linear.y),
        pitch=_clamp(-linear.x),
        gaz=_clamp(linear.z / control_vz_max),
        yaw=_clamp(-angular.z / control_yaw),
    )


def pcmd_to_physical(roll: float, pitch: float, gaz: float, yaw: float, euler_angle_max: float,
                     control_vz_max_mm: float, control_yaw: float) -> tuple[float, float, float, float]:
    """The drone's reading of a PCMD in ROS terms: (forward tilt rad, left tilt rad, climb m/s,
    counter-clockwise yaw rate rad/s)."""
    return (-pitch * euler_angle_max, -roll * euler_angle_max, gaz * control_vz_max_mm / 1000.0,
            -yaw * control_yaw)


def flight_state(navdata: Navdata | None) -> FlightState:
    """ardrone_autonomy-like state: emergency bit first, then the demo control state."""
    if navdata is None:
        return FlightState.UNKNOWN
    if navdata.state & DroneState.EMERGENCY:
        return FlightState.EMERGENCY
    major = navdata.control_state
    if major is None:
        if navdata.state & DroneState.FLY:
            return FlightState.FLYING
        return FlightState.LANDED if not navdata.bootstrap else FlightState.UNKNOWN
    try:
        return FLIGHT_STATES[ControlState(major)]
    except ValueError:
        return FlightState.UNKNOWN


@dataclass
class Telemetry:
    """One navdata packet in SI units and ROS frames; None = not in this packet."""

    flight_state: FlightState
    roll: float | None = None              # rad
    pitch: float | None = None             # rad, positive nose down (REP 103)
    yaw: float | None = None               # rad, counter-clockwise
    altitude: float | None = None          # m (fused estimate, demo)
    sonar_altitude: float | None = None    # m (raw ultrasound)
    body_velocity: tuple | None = None     # m/s (x fwd, y left, z up)
    battery_percent: float | None = None
    battery_voltage: float | None = None   # V
    angular_velocity: tuple | None = None  # rad/s body
    linear_acceleration: tuple | None = None  # m/s² body (specific force)
    time: float | None = None              # s since drone boot (time option)
    motors: tuple | None = None


def telemetry(navdata: Navdata) -> Telemetry:
    """Convert a packet's measurements to SI / REP 103, unchecked (non-finite values pass
    through: :func:`ardrone_driver.driver.validate_telemetry` decides what may be used)."""
    out = Telemetry(flight_state=flight_state(navdata))
    demo = navdata.demo
    if demo is not None:
        out.roll = math.radians(demo['phi'] / 1000.0)
        out.pitch = -math.radians(demo['theta'] / 1000.0)
        out.yaw = -math.radians(demo['psi'] / 1000.0)
        out.altitude = demo['altitude'] / 1000.0
        out.sonar_altitude = out.altitude
        out.body_velocity = (demo['vx'] / 1000.0, -demo['vy'] / 1000.0, -demo['vz'] / 1000.0)
        out.battery_percent = float(demo['vbat_flying_percentage'])
    alt = navdata.fields('altitude')
    if alt is not None:
        out.sonar_altitude = alt['altitude_raw'] / 1000.0
    phys = navdata.fields('phys_measures')
    if phys is not None:
        ax, ay, az = phys['phys_accs']
        out.linear_acceleration = (ax * G / 1000.0, -ay * G / 1000.0, -az * G / 1000.0)
        gx, gy, gz = phys['phys_gyros']
        out.angular_velocity = (math.radians(gx), -math.radians(gy), -math.radians(gz))
    raw = navdata.fields('raw_measures')
    if raw is not None:
        out.battery_voltage = raw['vbat_raw'] / 1000.0
    t = navdata.fields('time')
    if t is not None:
        out.time = (t['time'] >> 21) + (t['time'] & 0x1FFFFF) * 1e-6
    pwm = navdata.fields('pwm')
    if pwm is not None:
        out.motors = tuple(pwm['motor'])
    return out


def navdata_time(seconds: float) -> int:
    """Encode seconds as the time option's 11-bit seconds / 21-bit microseconds word."""
    whole = int(seconds) & 0x7FF
    micros = int((seconds - int(seconds)) * 1e6) & 0x1FFFFF
    return (whole << 21) | micros

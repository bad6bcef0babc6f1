"""Unit and frame conversions between the drone's wire values and ROS conventions (REP 103).

Drone frame: x forward, y right, z down; navdata angles in millidegrees (theta = pitch, nose up
positive; phi = roll; psi = yaw, clockwise positive), altitude in mm, velocities in mm/s
(docs/protocols/ardrone2.md §3.5). ROS: x forward, y left, z up, yaw counter-clockwise.
ardrone_autonomy's mapping is reproduced: rotX = phi, rotY = -theta, rotZ = -psi, vy and vz negated,
IMU y/z axes negated (docs/architecture.md §3.3).

cmd_vel (``robot_common.ardrone_interface``, the one definition shared with quad_sim_node): the
Twist becomes fractions of the drone's limits (normalized or SI units, clipped and reported), then
the PCMD roll = -left, pitch = -forward, gaz = +up, yaw = -CCW; all six components zero ⇒
auto-hover (PCMD flag 0); angular.x/y non-zero only prevents auto-hover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .navdata import ControlState, DroneState, Navdata
from robot_common.angles import quaternion_from_euler
from robot_common.ardrone_interface import DroneLimits, FlightState, MotionCommand, command_from_twist

__all__ = [
    'FLIGHT_STATES',
    'FlightState',
    'PcmdCommand',
    'Telemetry',
    'flight_state',
    'navdata_message_fields',
    'navdata_time',
    'pcmd_to_physical',
    'quaternion_from_euler',
    'telemetry',
    'twist_to_pcmd',
]

G = 9.80665

# One mapping: the drone's major control state (navdata ctrl_state >> 16) has the FlightState value
# of the same number (the message constants are ardrone_autonomy's Navdata.state codes).
FLIGHT_STATES = {control: FlightState(int(control)) for control in ControlState}


@dataclass(frozen=True)
class PcmdCommand:
    """One PCMD: the :class:`MotionCommand` (REP 103 fractions) in the drone's signs, roll = -left,
    pitch = -forward, gaz = +up, yaw = -CCW, each in [-1, 1]; ``hover`` = flag bit 0 clear;
    ``clipped`` names the cmd_vel components that were beyond their limit."""

    motion: MotionCommand

    @property
    def hover(self) -> bool:
        return self.motion.hover

    @property
    def clipped(self) -> tuple[str, ...]:
        return self.motion.clipped

    @property
    def roll(self) -> float:
        return _zero(-self.motion.left)

    @property
    def pitch(self) -> float:
        return _zero(-self.motion.forward)

    @property
    def gaz(self) -> float:
        return self.motion.up

    @property
    def yaw(self) -> float:
        return _zero(-self.motion.yaw)


DEFAULT_LIMITS = DroneLimits()


def twist_to_pcmd(linear, angular, units: str = 'normalized', limits: DroneLimits = DEFAULT_LIMITS) -> PcmdCommand:
    """Map a Twist (any object with x, y, z) to a PCMD under ``cmd_vel_units`` ``units``.

    Returns the :class:`PcmdCommand`; raises ValueError on NaN/Inf (or unknown units).
    """
    return PcmdCommand(command_from_twist(linear, angular, units, limits))


def _zero(value: float) -> float:
    return value + 0.0  # -0.0 → 0.0


def pcmd_to_physical(
    roll: float,
    pitch: float,
    gaz: float,
    yaw: float,
    euler_angle_max: float,
    control_vz_max_mm: float,
    control_yaw: float,
) -> tuple[float, float, float, float]:
    """The drone's reading of a PCMD in ROS terms: (forward tilt rad, left tilt rad, climb m/s,
    counter-clockwise yaw rate rad/s)."""
    return (-pitch * euler_angle_max, -roll * euler_angle_max, gaz * control_vz_max_mm / 1000.0, -yaw * control_yaw)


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


def control_state_of(state: FlightState) -> ControlState:
    """The major control state an emulated drone reports in ``state`` (emergency: landed, motors off)."""
    return ControlState(state.navdata_code())


@dataclass
class Telemetry:
    """One navdata packet in SI units and ROS frames; None = not in this packet."""

    flight_state: FlightState
    roll: float | None = None  # rad
    pitch: float | None = None  # rad, positive nose down (REP 103)
    yaw: float | None = None  # rad, counter-clockwise
    altitude: float | None = None  # m (fused estimate, demo)
    sonar_altitude: float | None = None  # m (raw ultrasound)
    body_velocity: tuple | None = None  # m/s (x fwd, y left, z up)
    battery_percent: float | None = None
    battery_voltage: float | None = None  # V
    angular_velocity: tuple | None = None  # rad/s body
    linear_acceleration: tuple | None = None  # m/s² body (specific force)
    time: float | None = None  # s since drone boot (time option)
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


def navdata_message_fields(navdata: Navdata) -> dict:
    """The fields of ``adaptive_nav_interfaces/msg/Navdata`` (ardrone_autonomy's Navdata, snake case)
    of one packet, in ardrone_autonomy's units (``src/ardrone_driver.cpp``'s conversion):

    battery_percent [%]; state = ctrl_state >> 16; rot_x = phi, rot_y = -theta, rot_z = -psi [deg];
    altd [mm]; vx, vy, vz [mm/s] with vy, vz negated (REP 103); ax, ay, az [g] from phys_accs / 1000
    with ay, az negated; mag_x/y/z raw (magneto mx/my/mz); pressure [Pa] and temp (pressure_raw);
    wind_* (wind_speed option); motor1-4 PWM; tags_* from vision_detect; tm [us] since boot.
    Options the packet lacks leave their fields 0 / empty. Non-finite floats are returned as they
    came (the node checks them before publishing). Never raises for a decoded packet.
    """
    out: dict = {'state': 0, 'battery_percent': 0.0}
    demo = navdata.demo
    if demo is not None:
        out.update(
            state=int(demo['ctrl_state']) >> 16,
            battery_percent=float(demo['vbat_flying_percentage']),
            rot_x=demo['phi'] / 1000.0,
            rot_y=-demo['theta'] / 1000.0,
            rot_z=-demo['psi'] / 1000.0,
            altd=int(demo['altitude']),
            vx=float(demo['vx']),
            vy=-float(demo['vy']),
            vz=-float(demo['vz']),
        )
    phys = navdata.fields('phys_measures')
    if phys is not None:
        ax, ay, az = phys['phys_accs']
        out.update(ax=ax / 1000.0, ay=-ay / 1000.0, az=-az / 1000.0)
    mag = navdata.fields('magneto')
    if mag is not None:
        out.update(mag_x=int(mag['mx']), mag_y=int(mag['my']), mag_z=int(mag['mz']))
    pressure = navdata.fields('pressure_raw')
    if pressure is not None:
        out.update(pressure=int(pressure['pression_meas']), temp=int(pressure['temperature_meas']))
    wind = navdata.fields('wind_speed')
    if wind is not None:
        out.update(
            wind_speed=float(wind['wind_speed']),
            wind_angle=float(wind['wind_angle']),
            wind_comp_angle=float(wind['wind_compensation_phi']),
        )
    pwm = navdata.fields('pwm')
    if pwm is not None:
        out.update({f'motor{i + 1}': int(m) & 0xFF for i, m in enumerate(pwm['motor'])})
    tags = navdata.fields('vision_detect')
    if tags is not None:
        n = max(0, min(4, int(tags['nb_detected'])))
        out.update(
            tags_count=n,
            tags_type=list(tags['type'][:n]),
            tags_xc=list(tags['xc'][:n]),
            tags_yc=list(tags['yc'][:n]),
            tags_width=list(tags['width'][:n]),
            tags_height=list(tags['height'][:n]),
            tags_orientation=[float(a) for a in tags['orientation_angle'][:n]],
            tags_distance=[float(d) for d in tags['dist'][:n]],
        )
    t = navdata.fields('time')
    if t is not None:
        out['tm'] = float((t['time'] >> 21) * 1_000_000 + (t['time'] & 0x1FFFFF))
    return out

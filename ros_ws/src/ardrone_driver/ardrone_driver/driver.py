"""The AR.Drone driver's logic without ROS: protocol → link → **driver** → node.

:class:`ArdroneDriver` owns an :class:`~ardrone_driver.link.ArdroneLink` and does everything the
node used to do besides ROS plumbing:

* **telemetry validation** (:func:`validate_telemetry`): every navdata measurement is checked
  before use. A non-finite or physically impossible value (an angle beyond ±180°, a speed beyond
  what the airframe can fly, an altitude below 0 or above the sonar range / configured ceiling, an
  IMU reading beyond the sensors' range) removes its group from the sample and is counted; it is
  never integrated and never published.
* **odometry**: the body velocity rotated by the yaw and integrated in the odometry frame,
  x += (cos ψ·vx − sin ψ·vy)·dt, y += (sin ψ·vx + cos ψ·vy)·dt, with dt capped at 0.5 s.
* **the cmd_vel watchdog**: a progressive command older than ``cmd_vel_timeout`` becomes hover.
* **flight-command reconciliation**: the take-off flag follows the drone's reported state. The
  drone rebooted (bootstrap navdata, or landed when navdata returns after a loss), landed by itself
  (it was airborne since the take-off request and reports landed: com-watchdog, low battery,
  emergency), or never left the ground within ``takeoff_timeout``: the driver commands landed, logs
  a WARN event and counts it; only a take-off request made after that flies again.
* **diagnostics**: the level, message and key/values of ``/diagnostics``.

The node calls :meth:`ArdroneDriver.update` (navdata) and :meth:`ArdroneDriver.tick` (commands)
from timers with a monotonic ``now``; both return at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from . import at_commands as at
from .conversions import FlightState, Telemetry, navdata_message_fields, quaternion_from_euler, telemetry, twist_to_pcmd
from .link import ArdroneLink, LinkPhase
from .navdata import DroneState, Navdata, state_names
from robot_common.ardrone_interface import CMD_VEL_UNITS, DroneLimits, FlightCommand
from robot_common.counters import EventCounters

# AR.Drone 2.0: top speed about 5 m/s (Parrot), a free fall from the 3 m default ceiling ends at
# about 7.7 m/s; 10 m/s leaves room for estimator transients and is still far from float garbage.
MAX_SPEED = 10.0  # m/s, norm of the body velocity
MAX_ANGLE = math.pi  # rad, the navdata angles are ±180°
MAX_ACCELERATION = 20.0 * 9.80665  # m/s², beyond the accelerometer's range
MAX_ANGULAR_RATE = math.radians(2000.0)  # rad/s, the gyroscope's widest range
MAX_BATTERY_VOLTAGE = 30.0  # V; the pack is a 3-cell LiPo (12.6 V full)
ODOMETRY_MAX_DT = 0.5  # s, a longer gap is not integrated as one step


@dataclass(frozen=True)
class TelemetryLimits:
    """What a real AR.Drone can report (see the module constants)."""

    max_altitude: float = 6.0  # m: the sonar's range, or the configured ceiling if higher
    max_speed: float = MAX_SPEED
    max_angle: float = MAX_ANGLE
    max_acceleration: float = MAX_ACCELERATION
    max_angular_rate: float = MAX_ANGULAR_RATE


# The measurement groups validate_telemetry removes, each counted as rejected_<group>.
TELEMETRY_GROUPS = ('attitude', 'velocity', 'altitude', 'imu', 'battery', 'battery_voltage', 'time')


class DriverCounters(EventCounters):
    """What the driver refused, clipped, requested and reconciled (all in ``/diagnostics``)."""

    NAMES = tuple(
        'cmd_vel_timeouts invalid_cmd_vel cmd_vel_clipped takeoff_requests flat_trims led_animations '
        'flight_animations camera_switches record_requests rejected_packets flight_reconciliations'.split()
    ) + tuple(f'rejected_{group}' for group in TELEMETRY_GROUPS)


def _finite_within(values, bound: float) -> bool:
    return all(math.isfinite(v) and abs(v) <= bound for v in values)


def validate_telemetry(tel: Telemetry, limits: TelemetryLimits) -> tuple[Telemetry, list[str]]:
    """Check every measurement of ``tel`` against ``limits``.

    Returns ``(clean, rejected)``: ``clean`` is ``tel`` with each implausible group set to None
    (``attitude`` = roll/pitch/yaw, ``velocity``, ``altitude`` = altitude and sonar, ``imu`` =
    angular velocity and linear acceleration, ``battery`` = percentage, ``battery_voltage``,
    ``time``), ``rejected`` the names of the groups removed. Never raises.
    """
    changes: dict = {}
    rejected: list[str] = []

    def reject(group: str, **fields) -> None:
        rejected.append(group)
        changes.update(fields)

    if tel.roll is not None and not _finite_within((tel.roll, tel.pitch, tel.yaw), limits.max_angle):
        reject('attitude', roll=None, pitch=None, yaw=None)
    if tel.body_velocity is not None:
        v = tel.body_velocity
        if not (all(math.isfinite(c) for c in v) and math.hypot(*v) <= limits.max_speed):
            reject('velocity', body_velocity=None)
    for name in ('altitude', 'sonar_altitude'):
        value = getattr(tel, name)
        if value is not None and not (math.isfinite(value) and 0.0 <= value <= limits.max_altitude):
            reject('altitude', altitude=None, sonar_altitude=None)
            break
    if tel.angular_velocity is not None and not _finite_within(tel.angular_velocity, limits.max_angular_rate):
        reject('imu', angular_velocity=None, linear_acceleration=None)
    elif tel.linear_acceleration is not None and not _finite_within(tel.linear_acceleration, limits.max_acceleration):
        reject('imu', angular_velocity=None, linear_acceleration=None)
    if tel.battery_percent is not None and not (0.0 <= tel.battery_percent <= 100.0):
        reject('battery', battery_percent=None)
    if tel.battery_voltage is not None and not (0.0 <= tel.battery_voltage <= MAX_BATTERY_VOLTAGE):
        reject('battery_voltage', battery_voltage=None)
    if tel.time is not None and not math.isfinite(tel.time):
        reject('time', time=None)
    return (replace(tel, **changes) if changes else tel), rejected


@dataclass(frozen=True)
class Sample:
    """One accepted navdata packet, validated, with what the node publishes from it.

    ``orientation`` (x, y, z, w) is present when the attitude is; ``odometry_xy`` when attitude,
    velocity and altitude all are (the pose was integrated with this packet).
    """

    telemetry: Telemetry
    orientation: tuple | None = None
    odometry_xy: tuple | None = None
    rejected: tuple = ()
    navdata: dict = field(default_factory=dict)  # adaptive_nav_interfaces/msg/Navdata fields


@dataclass(frozen=True)
class DriverEvent:
    level: str  # 'info' | 'warn' | 'error'
    key: str  # a stable name, for throttling and tests
    text: str


@dataclass
class DriverUpdate:
    samples: list = field(default_factory=list)
    events: list = field(default_factory=list)


@dataclass(frozen=True)
class DriverSettings:
    cmd_vel_timeout: float = 0.5  # s: older progressive command → hover
    takeoff_timeout: float = 5.0  # s: a take-off the drone never reports airborne is withdrawn
    min_forced_gap: float = 0.005  # s: a command-triggered send waits this long after the last
    cmd_vel_units: str = 'normalized'  # robot_common.ardrone_interface: 'normalized' | 'si'

    def validate(self) -> None:
        """Raise ValueError for a setting the driver cannot use."""
        if self.cmd_vel_units not in CMD_VEL_UNITS:
            raise ValueError(f'cmd_vel_units must be one of {", ".join(CMD_VEL_UNITS)}, got {self.cmd_vel_units!r}')
        for name in ('cmd_vel_timeout', 'takeoff_timeout'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number of seconds, got {value}')


class OdometryIntegrator:
    """Planar dead reckoning from the body velocity and the yaw (module docstring)."""

    def __init__(self) -> None:
        self.x = 0.0
        self.y = 0.0
        self.last_time: float | None = None

    def update(self, yaw: float, vx: float, vy: float, now: float) -> tuple[float, float]:
        """Integrate one validated sample received at ``now``; returns the position (x, y)."""
        if self.last_time is not None:
            dt = min(ODOMETRY_MAX_DT, max(0.0, now - self.last_time))
            c, s = math.cos(yaw), math.sin(yaw)
            self.x += (c * vx - s * vy) * dt
            self.y += (s * vx + c * vy) * dt
        self.last_time = now
        return self.x, self.y


class ArdroneDriver:
    """ROS-free driver core over an :class:`ArdroneLink` (module docstring)."""

    def __init__(
        self,
        link: ArdroneLink,
        settings: DriverSettings = DriverSettings(),
        limits: TelemetryLimits = TelemetryLimits(),
    ):
        settings.validate()
        self.link = link
        self.settings = settings
        self.limits = limits
        self.stats = DriverCounters()
        self.odometry = OdometryIntegrator()
        self.last_cmd_vel: float | None = None
        self.last_state: FlightState | None = None
        self.last_reconciliation = ''
        self._takeoff_requested_at: float | None = None
        self._airborne_since_request = False
        self._was_up = False
        self._lost_since_last_packet = False
        self._events: list[DriverEvent] = []
        self._rate_count = 0
        self._rate_since: float | None = None
        self.commands_received = 0
        self.last_command: FlightCommand | None = None
        self.camera_channel = 0
        link.listeners.append(self._on_navdata)

    def _received(self, command: FlightCommand) -> None:
        self.commands_received += 1
        self.last_command = command

    # ------------------------------------------------------------------ requests
    def request_takeoff(self, now: float) -> str | None:
        """A take-off request; returns None when accepted, else the reason it was refused.
        Counted as received either way (``commands_received``)."""
        self._received(FlightCommand.TAKEOFF)
        if not self.link.link_up:
            return 'no navdata from the drone'
        if self.link.emergency:
            return 'drone in emergency (send reset first)'
        self._takeoff_requested_at = now
        self._airborne_since_request = self.link.flying
        self.link.takeoff()
        self.stats.count('takeoff_requests')
        self.send_now(now)
        return None

    def request_land(self, now: float) -> None:
        self._received(FlightCommand.LAND)
        self._takeoff_requested_at = None
        self.link.land()
        self.send_now(now)

    def request_reset(self, now: float) -> None:
        """Toggle the drone's emergency state (REF bit 8); withdraws any take-off request."""
        self._received(FlightCommand.RESET)
        self._takeoff_requested_at = None
        self.link.toggle_emergency()
        self.send_now(now)

    def handle_cmd_vel(self, linear, angular, now: float) -> bool:
        """A new ``cmd_vel`` (objects with x, y, z) in ``settings.cmd_vel_units``. A non-finite one is
        counted and makes the drone hover; a component beyond its limit is clipped and counted
        (``cmd_vel_clipped``). Returns whether it was accepted."""
        self.last_cmd_vel = now
        config = self.link.config
        limits = DroneLimits(config.euler_angle_max, config.control_vz_max, config.control_yaw)
        try:
            cmd = twist_to_pcmd(linear, angular, self.settings.cmd_vel_units, limits)
        except ValueError as exc:
            self.stats.count('invalid_cmd_vel')
            self._event('warn', 'invalid_cmd_vel', f'{exc}; hovering')
            self.link.hover()
            return False
        if cmd.clipped:
            self.stats.count('cmd_vel_clipped')
            self._event(
                'warn',
                'cmd_vel_clipped',
                f'cmd_vel {", ".join(cmd.clipped)} beyond the limit in {self.settings.cmd_vel_units} units: '
                'clipped (cmd_vel_clipped in /diagnostics)',
            )
        if cmd.hover:
            self.link.hover()
        else:
            self.link.set_motion(cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw)
        self.send_now(now)
        return True

    # ------------------------------------------------------------------ services (ardrone_autonomy's)
    def request_flat_trim(self) -> str | None:
        """AT*FTRIM; returns None when sent, else why not (flying, or no link)."""
        if not self.link.link_up:
            return 'no navdata from the drone'
        if self.link.flying:
            return 'flat trim only on the ground (the drone is flying)'
        self.link.flat_trim()
        self.stats.count('flat_trims')
        return None

    def _configure(self, items: list[tuple[str, str]], counter: str) -> str | None:
        if not self.link.link_up:
            return 'no navdata from the drone'
        for key, value in items:
            self.link.configure(key, value)
        self.stats.count(counter)
        return None

    def request_led_animation(self, kind: int, frequency: float, duration: int) -> str | None:
        """CONFIG leds:leds_anim; returns None when queued, else the reason it was refused."""
        try:
            item = at.led_animation_config(kind, frequency, duration)
        except at.ATError as exc:
            return str(exc)
        return self._configure([item], 'led_animations')

    def request_flight_animation(self, kind: int, duration_ms: int) -> str | None:
        """CONFIG control:flight_anim (only while flying); returns None when queued, else why not."""
        try:
            item = at.flight_animation_config(kind, duration_ms)
        except at.ATError as exc:
            return str(exc)
        if not self.link.flying:
            return 'flight animations only while flying'
        return self._configure([item], 'flight_animations')

    def request_camera_channel(self, channel: int | None = None) -> str | None:
        """CONFIG video:video_channel; ``None`` toggles front/bottom. Returns None or the reason."""
        target = (self.camera_channel + 1) % len(at.VIDEO_CHANNELS) if channel is None else int(channel)
        try:
            item = at.video_channel_config(target)
        except at.ATError as exc:
            return str(exc)
        refused = self._configure([item], 'camera_switches')
        if refused is None:
            self.camera_channel = target
        return refused

    def request_record(self, enable: bool, date: str) -> str | None:
        """setrecord: the codec and userbox CONFIGs; returns None when queued, else the reason."""
        return self._configure(at.record_configs(enable, date), 'record_requests')

    def send_now(self, now: float) -> None:
        """Send the command datagram now unless one left less than ``min_forced_gap`` ago."""
        last = self.link.last_send
        if last is None or now - last >= self.settings.min_forced_gap:
            self.link.tick(now, force=True)

    # ------------------------------------------------------------------ periodic
    def tick(self, now: float) -> list[DriverEvent]:
        """cmd_vel watchdog, take-off confirmation timeout, periodic command; returns the events."""
        if (
            self.last_cmd_vel is not None
            and self.link.progressive
            and now - self.last_cmd_vel > self.settings.cmd_vel_timeout
        ):
            self.stats.count('cmd_vel_timeouts')
            self._event(
                'warn', 'cmd_vel_timeout', f'cmd_vel older than {self.settings.cmd_vel_timeout:.2f} s: hovering'
            )
            self.link.hover()
        if (
            self.link.fly
            and not self._airborne_since_request
            and self._takeoff_requested_at is not None
            and now - self._takeoff_requested_at > self.settings.takeoff_timeout
        ):
            self._reconcile(f'take-off not confirmed by the drone within {self.settings.takeoff_timeout:.1f} s')
        self.link.tick(now)
        if self._was_up and not self.link.link_up:
            self._lost_since_last_packet = True
            self._event('error', 'navdata_lost', 'navdata lost: hovering and re-triggering the drone')
        self._was_up = self.link.link_up
        return self.pop_events()

    def update(self, now: float) -> DriverUpdate:
        """Drain the link; returns the validated samples and the events since the last call."""
        out = DriverUpdate()
        for packet in self.link.poll():
            out.samples.append(self._sample(packet, now))
        out.events = self.pop_events()
        return out

    def receive(self, data: bytes, addr, now: float) -> Sample | None:
        """One navdata datagram from ``addr`` without the socket (lock-step tests, fuzzing):
        the validated sample, or None when the link dropped the datagram."""
        packet = self.link.handle_navdata(data, addr, now)
        return None if packet is None else self._sample(packet, now)

    def pop_events(self) -> list[DriverEvent]:
        events, self._events = self._events, []
        return events

    # ------------------------------------------------------------------ navdata
    def _on_navdata(self, packet: Navdata) -> None:
        """Reconcile the take-off flag with the drone's state, before the next command leaves."""
        if not self._was_up and self.link.link_up:
            self._event('info', 'link_up', 'navdata link up')
        airborne = bool(packet.state & DroneState.FLY)
        after_loss = self._lost_since_last_packet
        self._lost_since_last_packet = False
        self._was_up = True
        if not self.link.fly:
            return
        if airborne:
            self._airborne_since_request = True
            return
        if packet.bootstrap:
            self._reconcile('drone rebooted (bootstrap navdata) while a take-off was commanded')
        elif after_loss:
            self._reconcile('drone reports landed after a navdata loss (rebooted or landed out of contact)')
        elif self._airborne_since_request:
            causes = [
                n
                for n in state_names(packet.state)
                if n in ('COM_LOST', 'COM_WATCHDOG', 'VBAT_LOW', 'EMERGENCY', 'CUTOUT', 'ANGLES_OUT_OF_RANGE')
            ]
            self._reconcile(
                'uncommanded landing: the drone reports landed' + (f' ({", ".join(causes)})' if causes else '')
            )

    def _reconcile(self, reason: str) -> None:
        self.link.land()
        self._takeoff_requested_at = None
        self._airborne_since_request = False
        self.stats.count('flight_reconciliations')
        self.last_reconciliation = reason
        self._event('warn', 'reconciliation', f'{reason}: commanding landed; a new take-off request is needed')

    def _sample(self, packet: Navdata, now: float) -> Sample:
        self._rate_count += 1
        tel, rejected = validate_telemetry(telemetry(packet), self.limits)
        state = tel.flight_state
        if state != self.last_state:
            self._event('info', 'state', f'drone state: {state.label}')
            self.last_state = state
        if rejected:
            self.stats.count('rejected_packets')
            for group in rejected:
                self.stats.count(f'rejected_{group}')
            self._event('warn', 'rejected', f'navdata #{packet.sequence}: implausible {", ".join(rejected)} dropped')
        orientation = xy = None
        if tel.roll is not None and tel.pitch is not None and tel.yaw is not None:
            orientation = quaternion_from_euler(tel.roll, tel.pitch, tel.yaw)
            if tel.body_velocity is not None and tel.altitude is not None:
                xy = self.odometry.update(tel.yaw, tel.body_velocity[0], tel.body_velocity[1], now)
        return Sample(tel, orientation, xy, tuple(rejected), navdata_message_fields(packet))

    def _event(self, level: str, key: str, text: str) -> None:
        self._events.append(DriverEvent(level, key, text))

    # ------------------------------------------------------------------ diagnostics
    def diagnostics(self, now: float) -> tuple[str, str, dict]:
        """``(level 'OK'|'WARN'|'ERROR', message, {key: value})`` for ``/diagnostics``; the navdata
        rate is measured since the previous call."""
        since = self._rate_since if self._rate_since is not None else now
        rate = self._rate_count / (now - since) if now > since else 0.0
        self._rate_count, self._rate_since = 0, now
        link = self.link
        state = link.last_navdata.state if link.last_navdata is not None else 0
        alarms = [n for n in state_names(state) if n in ('COM_WATCHDOG', 'VBAT_LOW', 'EMERGENCY')]
        if not link.link_up:
            level, message = 'ERROR', 'navdata lost'
        elif link.phase != LinkPhase.RUNNING:
            level, message = 'WARN', f'bring-up: {link.phase}'
        elif alarms:
            level, message = 'WARN', 'drone reports ' + ', '.join(alarms)
        else:
            level, message = 'OK', 'navdata streaming'
        values = {
            'link': 'up' if link.link_up else 'lost',
            'phase': str(link.phase),
            'navdata_rate_hz': f'{rate:.1f}',
            'navdata_age_s': f'{link.navdata_age(now):.3f}',
            'flight_state': (self.last_state or FlightState.UNKNOWN).label,
            'takeoff_commanded': link.fly,
            **link.stats.snapshot(),
            **self.stats.snapshot(),
            'cmd_vel_units': self.settings.cmd_vel_units,
            'commands_received': self.commands_received,
            'last_command': self.last_command.value if self.last_command else '-',
            'camera_channel': self.camera_channel,
            'last_reconciliation': self.last_reconciliation or '-',
            'drone_state': ' '.join(state_names(state)),
        }
        return level, message, values

    # ------------------------------------------------------------------ shutdown
    def landing_needed(self) -> bool:
        """True when the drone is flying with a live link (the node lands it at shutdown)."""
        return self.link.flying and self.link.link_up

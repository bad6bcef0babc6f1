"""The drone's side of the protocol, without sockets: AT command interpretation, handshake state,
watchdog, and navdata packet construction from quad_sim's AR.Drone model
(docs/protocols/ardrone2.md §4, "minimal drone-side state machine").

The physics and the onboard controller (take-off to ≈1 m, hover on the all-zero command, landing,
emergency) are :class:`quad_sim.drone_sim.DroneSimulator`; this module only translates the wire
protocol to its calls and its observation back to navdata.

Navdata content: bootstrap = header + checksum; demo mode = the default option mask 65537
(demo + vision_detect, 500 bytes); full mode = every option 0..27 (1916 bytes, 2120 with the
firmware-2.4 GPS block) unless the client configured another ``general:navdata_options`` mask.
Sign conventions follow ardrone_autonomy's conversion (see :mod:`ardrone_driver.conversions`).
Behaviour the sources only imply is marked *(inferred)* in docs/protocols/ardrone2.md §4: REF bit 9
take-off needs the bit to have been low since the last landing/emergency, bit 8 toggles on its
rising edge, PCMD_MAG's heading is ignored.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

from . import at_commands as at
from . import navdata as nd
from .conversions import control_state_of, navdata_time, pcmd_to_physical
from .navdata import ControlState, DroneState
from .navdata_options import FULL_MODE_TAGS, LAYOUTS, default_fields
from robot_common.ardrone_interface import FlightState as FS
from robot_common.counters import EventCounters

# The simulator is built with the widest documented limits; configured limits scale into them.
SIM_EULER_MAX = 0.52
SIM_VZ_MAX = 2.0
SIM_YAW_MAX = 6.11
# State bits a healthy AR.Drone reports (threads running, PIC ok, camera ready, altitude control).
BASE_STATE = (
    DroneState.ALTITUDE
    | DroneState.CAMERA
    | DroneState.PIC_VERSION
    | DroneState.ATCODEC_THREAD_ON
    | DroneState.NAVDATA_THREAD_ON
    | DroneState.VIDEO_THREAD_ON
    | DroneState.ACQ_THREAD_ON
)
HOVER_LOST_COM_MINOR = 8
DEMO_MASK = (1 << 0) | (1 << 16)  # default general:navdata_options = 65537 (§3.4)
FULL_MASK = sum(1 << t for t in FULL_MODE_TAGS)
AIRBORNE = (FS.TAKING_OFF, FS.HOVERING, FS.FLYING, FS.LANDING)
EFFECT_KEYS = (
    'leds:leds_anim',
    'control:flight_anim',
    'video:video_channel',
    'video:video_codec',
    'userbox:userbox_cmd',
)


@dataclass
class ProtocolTimings:
    watchdog_bit: float = 0.05  # s without commands → state bit 30 (§2.6)
    watchdog_hover: float = 0.25  # s without commands → hover (general:com_watchdog note)
    com_lost: float = 2.0  # s without commands → bit 13, land, stop streaming, seq reset
    demo_rate: float = 15.0  # Hz
    full_rate: float = 200.0  # Hz


class ProtocolStats(EventCounters):
    """What the emulated drone received and did: ``commands`` accepted, ``malformed`` unparsable,
    ``sequence_dropped`` refused by the sequence-number rule (§2.2), ``bad_values`` effect CONFIGs
    (LEDs, animations, camera, recording) with an unusable value; ``by_name`` tallies the accepted
    commands by name."""

    NAMES = (
        'commands malformed sequence_dropped navdata_sent configs ftrims calibrations takeoffs landings '
        'emergency_toggles com_lost_events bad_values'
    )

    def __init__(self, **initial: int) -> None:
        super().__init__(**initial)
        self.by_name: Counter[str] = Counter()


@dataclass
class DroneEffects:
    """What the drone's CONFIG commands for LEDs, animations, camera and recording did (the
    emulator's status line and tests read it)."""

    led_animation: int | None = None  # SDK LED animation id (leds:leds_anim)
    led_frequency: float = 0.0  # Hz
    led_duration: int = 0  # s
    led_animations: int = 0
    flight_animation: int | None = None  # control:flight_anim id
    flight_animations: int = 0
    video_channel: int = 0  # video:video_channel, 0 front / 1 bottom (AR.Drone 2.0)
    video_codec: int | None = None
    recording: bool = False  # userbox:userbox_cmd start (1) / stop (0)


DEFAULT_CONFIG = {
    'general:navdata_demo': 'TRUE',
    'general:navdata_options': str(DEMO_MASK),
    'general:com_watchdog': '2',
    'control:euler_angle_max': '0.2094',
    'control:control_vz_max': '700',
    'control:control_yaw': '1.745',
    'control:altitude_max': '3000',
    'control:altitude_min': '50',
    'control:outdoor': 'FALSE',
    'video:video_channel': '0',
    'custom:session_id': '00000000',
    'custom:profile_id': '00000000',
    'custom:application_id': '00000000',
}
RANGES = {  # documented ranges (§2.5); out-of-range values are clamped like the firmware does
    'control:euler_angle_max': (0.0, 0.52),
    'control:control_vz_max': (200.0, 2000.0),
    'control:control_yaw': (0.7, 6.11),
    'control:altitude_max': (500.0, 100000.0),
    'control:altitude_min': (50.0, 10000.0),
}


class DroneProtocol:
    """State of one emulated drone. Times are seconds on any monotonic clock."""

    def __init__(
        self,
        simulator=None,
        timings: ProtocolTimings | None = None,
        gps_block_216: bool = False,
        full_mode_mask: int = FULL_MASK,
    ):
        if simulator is None:
            from quad_sim.drone_sim import DroneSimulator  # heavy (scipy): only when needed

            simulator = DroneSimulator(
                preset='ardrone2', euler_angle_max=SIM_EULER_MAX, control_vz_max=SIM_VZ_MAX, control_yaw=SIM_YAW_MAX
            )
        self.sim = simulator
        self.timings = timings or ProtocolTimings()
        self.gps_block_216 = gps_block_216
        self.full_mode_mask = full_mode_mask
        self.stats = ProtocolStats()
        self.config = dict(DEFAULT_CONFIG)
        self.bootstrap = True
        self.demo_mode = True
        self.ack = False
        self.watchdog_bit = True  # nothing received yet
        self.com_lost = False
        self.streaming = False
        self.last_seq = 0
        self._await_seq_reset = False
        self.last_command_time: float | None = None
        self.session_start: float | None = None
        self.start_bit = False
        self._select_prev = False
        self._start_armed = True
        self._pcmd: tuple | None = None  # (flag, roll, pitch, gaz, yaw) of the last PCMD
        self._watchdog_hover = False
        self.navdata_sequence = 0
        self.last_ref_seq = 0
        self.events: list[str] = []
        self._sim_start = None
        self.ctrl4_requests = 0
        self.effects = DroneEffects()
        self._animation_until: float | None = None

    # --- configuration values ------------------------------------------------------------------

    def _num(self, key: str) -> float:
        try:
            value = float(self.config[key])
        except (KeyError, ValueError):
            value = float(DEFAULT_CONFIG[key])
        low, high = RANGES.get(key, (-math.inf, math.inf))
        return min(high, max(low, value)) if math.isfinite(value) else float(DEFAULT_CONFIG[key])

    @property
    def euler_angle_max(self) -> float:
        return self._num('control:euler_angle_max')

    @property
    def control_vz_max(self) -> float:  # mm/s
        return self._num('control:control_vz_max')

    @property
    def control_yaw(self) -> float:
        return self._num('control:control_yaw')

    @property
    def altitude_max(self) -> float:  # m
        return self._num('control:altitude_max') / 1000.0

    @property
    def navdata_rate(self) -> float:
        return self.timings.demo_rate if (self.demo_mode or self.bootstrap) else self.timings.full_rate

    # --- navdata session -----------------------------------------------------------------------

    def navdata_trigger(self, now: float) -> None:
        """Any datagram on the navdata port starts (or restarts) streaming to its sender."""
        if not self.streaming:
            self.events.append('navdata session started')
        self.streaming = True
        if self.session_start is None or self.com_lost:
            self.session_start = now
            self.last_command_time = None

    # --- AT commands ---------------------------------------------------------------------------

    def handle_datagram(self, data: bytes, now: float) -> None:
        commands, malformed = at.parse_datagram(data)
        self.stats.count('malformed', malformed)
        for command in commands:
            self.handle_command(command, now)

    def handle_command(self, cmd: at.ParsedCommand, now: float) -> None:
        # Greater than the last, or 1 (reset); after a com loss only 1 is accepted (§2.2).
        if not (cmd.seq == 1 or (cmd.seq > self.last_seq and not self._await_seq_reset)):
            self.stats.count('sequence_dropped')
            return
        self._await_seq_reset = False
        self.last_seq = cmd.seq
        self.last_command_time = now
        self.stats.count('commands')
        self.stats.by_name[cmd.name] += 1
        if self.com_lost:
            self.com_lost = False
            self.events.append('communication restored')
        if self._watchdog_hover:
            self._watchdog_hover = False
        handler = getattr(self, f'_on_{cmd.name.lower()}', None)
        if handler is not None:
            handler(cmd, now)

    def _on_ref(self, cmd, now):
        value = cmd.args[0]
        self.last_ref_seq = cmd.seq
        start = bool(value & at.REF_START)
        select = bool(value & at.REF_SELECT)
        if select and not self._select_prev:
            self.sim.toggle_emergency()
            self.stats.count('emergency_toggles')
            self._start_armed = False
            self.events.append(f'emergency toggled → {self.sim.flight_state.label}')
        self._select_prev = select
        state = self.sim.flight_state
        if not start:
            self._start_armed = True
            if state in (FS.TAKING_OFF, FS.HOVERING, FS.FLYING):
                self.sim.land()
                self.stats.count('landings')
                self.events.append('landing')
        elif state == FS.LANDED and self._start_armed and not select:
            self.sim.takeoff()
            self._start_armed = False
            self._pcmd = None
            self.stats.count('takeoffs')
            if self._sim_start is None:
                self._sim_start = self.sim.time
            self.events.append('taking off')
        self.start_bit = start

    def _on_pcmd(self, cmd, now):
        self._pcmd = (cmd.args[0], *(at.int_to_float(a) for a in cmd.args[1:5]))
        self._apply_pcmd()

    def _on_pcmd_mag(self, cmd, now):
        # psi / psi_accuracy (absolute control) are not modelled: treated as a relative PCMD.
        self._pcmd = (cmd.args[0], *(at.int_to_float(a) for a in cmd.args[1:5]))
        self._apply_pcmd()

    def _apply_pcmd(self):
        if self._pcmd is None or self._watchdog_hover or self.sim.flight_state not in (FS.HOVERING, FS.FLYING):
            return
        flag, roll, pitch, gaz, yaw = self._pcmd
        values = [v if math.isfinite(v) else 0.0 for v in (roll, pitch, gaz, yaw)]
        if not flag & at.PCMD_PROGRESSIVE:
            self.sim.hover()
            return
        roll, pitch, gaz, yaw = (min(1.0, max(-1.0, v)) for v in values)
        forward, left, climb, yaw_rate = pcmd_to_physical(
            roll, pitch, gaz, yaw, self.euler_angle_max, self.control_vz_max, self.control_yaw
        )
        if climb > 0 and self.sim.observation().position[2] >= self.altitude_max:
            climb = 0.0
        self.sim.set_command(forward / SIM_EULER_MAX, left / SIM_EULER_MAX, climb, yaw_rate)

    def _on_ftrim(self, cmd, now):
        if self.sim.flight_state == FS.LANDED:
            self.stats.count('ftrims')
            self.events.append('flat trim')

    def _on_calib(self, cmd, now):
        if self.sim.flight_state in (FS.HOVERING, FS.FLYING):
            self.stats.count('calibrations')
            self.events.append('magnetometer calibration')

    def _on_config(self, cmd, now):
        key, value = cmd.args
        self.stats.count('configs')
        self.config[key] = value
        self.ack = True
        self.events.append(f'config {key} = {value}')
        if key == 'general:navdata_demo':
            self.bootstrap = False
            self.demo_mode = value.upper() == 'TRUE'
            self.events.append(f'navdata mode: {"demo" if self.demo_mode else "full"}')
        elif key in EFFECT_KEYS:
            try:
                self._effect(key, value)
            except (ValueError, IndexError) as exc:
                self.stats.count('bad_values')
                self.events.append(f'ignored {key} = {value!r}: {exc}')

    def _effect(self, key: str, value: str) -> None:
        """LED / flight animations, camera channel and recording, as the drone acts on them."""
        effects = self.effects
        if key == 'leds:leds_anim':  # "id,freq as float bits,duration s" (docs/protocols/ardrone2.md §2.3)
            anim, freq_bits, duration = (int(v) for v in value.split(','))
            effects.led_animation, effects.led_frequency = anim, at.int_to_float(freq_bits)
            effects.led_duration, effects.led_animations = duration, effects.led_animations + 1
            self.events.append(f'led animation {anim} at {effects.led_frequency:g} Hz for {duration} s')
        elif key == 'control:flight_anim':  # "id,duration ms"
            anim, duration = (int(v) for v in value.split(','))
            if self.sim.flight_state not in (FS.HOVERING, FS.FLYING):
                self.events.append(f'flight animation {anim} ignored: not flying')
                return
            effects.flight_animation, effects.flight_animations = anim, effects.flight_animations + 1
            self._animation_until = self.sim.time + max(0, duration) / 1000.0
            self.events.append(f'flight animation {anim} for {duration} ms')
        elif key == 'video:video_channel':
            effects.video_channel = int(value)
            self.events.append(f'video channel {effects.video_channel}')
        elif key == 'video:video_codec':
            effects.video_codec = int(value)
        elif key == 'userbox:userbox_cmd':
            effects.recording = int(value.split(',')[0]) == at.USERBOX_CMD_START
            self.events.append(f'recording {"started" if effects.recording else "stopped"}')

    def animation_active(self) -> bool:
        """True while a flight animation plays (the drone reports TRANS_LOOPING)."""
        if self._animation_until is None:
            return False
        if self.sim.time >= self._animation_until or self.sim.flight_state not in (FS.HOVERING, FS.FLYING):
            self._animation_until = None
            return False
        return True

    def _on_config_ids(self, cmd, now):
        self.config['custom:session_id'], self.config['custom:profile_id'], self.config['custom:application_id'] = (
            cmd.args
        )

    def _on_comwdg(self, cmd, now):
        self.watchdog_bit = False

    def _on_ctrl(self, cmd, now):
        mode = cmd.args[0]
        if mode == at.CtrlMode.ACK:
            self.ack = False
        elif mode == at.CtrlMode.CFG_GET:
            self.ctrl4_requests += 1

    def configuration_text(self) -> bytes:
        """The configuration dump sent on TCP 5559 after ``AT*CTRL=n,4,0``."""
        lines = ''.join(f'{k} = {v}\n' for k, v in sorted(self.config.items()))
        return lines.encode('ascii', 'replace') + b'\0'

    # --- time ----------------------------------------------------------------------------------

    def advance(self, dt: float, now: float) -> None:
        """Advance physics by ``dt`` and run the watchdog at time ``now``."""
        self._watchdog(now)
        if self._pcmd is not None and not self._watchdog_hover:
            self._apply_pcmd()  # re-evaluates the altitude ceiling as the drone climbs
        if dt > 0:
            self.sim.advance(dt)

    def _watchdog(self, now: float) -> None:
        ref = self.last_command_time if self.last_command_time is not None else self.session_start
        if ref is None:
            return
        idle = now - ref
        if idle > self.timings.watchdog_bit:
            self.watchdog_bit = True
        if (
            idle > self.timings.watchdog_hover
            and not self._watchdog_hover
            and self.sim.flight_state in (FS.HOVERING, FS.FLYING)
        ):
            self._watchdog_hover = True
            self.sim.hover()
            self.events.append('watchdog: hovering')
        if idle > self.timings.com_lost and not self.com_lost and self.last_command_time is not None:
            self.com_lost = True
            self.stats.count('com_lost_events')
            self.streaming = False
            self.last_seq = 0
            self._await_seq_reset = True
            self._start_armed = False
            if self.sim.flight_state in (FS.TAKING_OFF, FS.HOVERING, FS.FLYING):
                self.sim.land()
            self.events.append('communication lost: landing, navdata stopped')

    # --- navdata -------------------------------------------------------------------------------

    def state_word(self) -> int:
        """The navdata state mask: ``BASE_STATE`` plus the bits of what the drone is doing (§3.3)."""
        fs = self.sim.flight_state
        bits = (
            (fs in AIRBORNE, DroneState.FLY),
            (self.start_bit, DroneState.USER_FEEDBACK_START),
            (self.ack, DroneState.COMMAND),
            (self.bootstrap, DroneState.NAVDATA_BOOTSTRAP),
            (self.demo_mode and not self.bootstrap, DroneState.NAVDATA_DEMO),
            (self.com_lost, DroneState.COM_LOST),
            (self.watchdog_bit, DroneState.COM_WATCHDOG),
            (fs == FS.EMERGENCY, DroneState.EMERGENCY),
            (self.sim.battery_percent < 20.0, DroneState.VBAT_LOW),
        )
        state = int(BASE_STATE)
        for on, bit in bits:
            if on:
                state |= bit
        return state

    def build_navdata(self) -> bytes:
        self.navdata_sequence += 1
        state = self.state_word()
        if self.bootstrap:
            packet = nd.encode(state, self.navdata_sequence)
        else:
            mask = DEMO_MASK if self.demo_mode else self._full_mask()
            packet = nd.encode(state, self.navdata_sequence, self._options(mask), vision_flag=1)
        self.stats.count('navdata_sent')
        return packet

    def _full_mask(self) -> int:
        try:
            configured = int(self.config.get('general:navdata_options', FULL_MASK))
        except ValueError:
            configured = FULL_MASK
        return configured if configured != DEMO_MASK else self.full_mode_mask

    def _options(self, mask: int) -> list:
        obs = self.sim.observation()
        fs = obs.flight_state
        roll, pitch, yaw = (float(a) for a in obs.euler)
        bvx, bvy, bvz = (float(v) for v in obs.body_velocity)
        vz_world = float(obs.velocity[2])
        z = float(obs.position[2])
        sonar_mm = int(round(max(0.0, float(obs.sonar_altitude)) * 1000.0))
        theta = -math.degrees(pitch) * 1000.0
        phi = math.degrees(roll) * 1000.0
        psi = -math.degrees(math.atan2(math.sin(yaw), math.cos(yaw))) * 1000.0
        minor = HOVER_LOST_COM_MINOR if (self._watchdog_hover and fs == FS.HOVERING) else 0
        major = ControlState.TRANS_LOOPING if self.animation_active() else control_state_of(fs)
        battery = float(obs.battery_percent)
        values: dict[int, dict] = {
            0: dict(
                ctrl_state=(int(major) << 16) | minor,
                vbat_flying_percentage=int(round(battery)),
                theta=theta,
                phi=phi,
                psi=psi,
                altitude=sonar_mm,
                vx=bvx * 1000.0,
                vy=-bvy * 1000.0,
                vz=-vz_world * 1000.0,
                detection_camera_type=3,
            ),
            1: dict(time=navdata_time(self.sim.time)),
            2: dict(vbat_raw=int(10000 + 26 * battery), alt_temp_raw=sonar_mm),
            3: dict(
                accs_temp=45.0,
                phys_accs=tuple(c * 1000.0 / 9.80665 for c in _frd(obs.linear_acceleration)),
                phys_gyros=tuple(math.degrees(c) for c in _frd(obs.angular_velocity)),
            ),
            5: dict(theta_a=theta, phi_a=phi),
            9: dict(motor=tuple(_motor_pwm(w) for w in obs.rotor_speeds)),
            10: dict(
                altitude_vision=int(round(z * 1000.0)), altitude_vz=vz_world * 1000.0, altitude_raw=sonar_mm, obs_alt=z
            ),
            13: dict(altitude_capture=sonar_mm, body_v=(bvx * 1000.0, -bvy * 1000.0, -bvz * 1000.0)),
            19: dict(atcmd_ref_seq=self.last_ref_seq),
            22: dict(heading_fusion_unwrapped=psi / 1000.0, magneto_calibration_ok=1),
            24: dict(est_z=z, est_zdot=vz_world),
            26: dict(link_quality=1),
        }
        options: list[tuple[int, Any]] = []
        for tag in sorted(LAYOUTS):
            if tag == 0xFFFF or not mask & (1 << tag):
                continue
            if tag == 27 and self.gps_block_216:
                options.append((27, bytes(212)))
                continue
            fields = default_fields(tag)
            fields.update(values.get(tag, {}))
            options.append((tag, fields))
        return options


def _frd(v) -> tuple:
    """Body FLU vector → the drone's x-forward / y-right / z-down axes."""
    return (float(v[0]), -float(v[1]), -float(v[2]))


def _motor_pwm(omega: float) -> int:
    return int(max(0, min(255, round(float(omega) / 1100.0 * 255))))

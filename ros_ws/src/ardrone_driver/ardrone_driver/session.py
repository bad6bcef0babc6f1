"""The host's side of an AR.Drone session without sockets: protocol → **session** → link → driver → node
(docs/protocols/ardrone2.md §1.1, §2.2, §2.6, §3.2).

:class:`ArdroneSession` is a pure function of time and datagrams: it is given every navdata
datagram with its source address and arrival time (:meth:`ArdroneSession.handle_navdata`) and is
asked, at a time ``now``, for the datagrams to send (:meth:`ArdroneSession.outgoing`, each tagged
with the drone port it is for). It never reads a clock and never touches a socket; the socket
shell :class:`ardrone_driver.link.ArdroneLink` does both.

Bring-up (:class:`LinkPhase`): wake-up datagram to 5554 (WAITING) → bootstrap navdata (state bit
11, BOOTSTRAP) → ``AT*CONFIG general:navdata_demo`` (CONFIGURING) → wait for the ACK bit 6 →
``AT*CTRL=n,5,0`` until bit 6 clears → next configuration key, one in flight at a time → RUNNING.
Every ``command_period`` one datagram carries ``AT*REF`` + ``AT*PCMD`` (+ ``AT*COMWDG`` when the
drone reports bit 30, + the pending configuration step). No valid navdata for ``navdata_timeout``
→ the link is lost: re-send the wake-up, restart the AT numbering at 1 (the drone drops a client
after 2 s and expects 1 again), reset the navdata sequence filter, redo the configuration when
bootstrap navdata reappears.
"""

from __future__ import annotations

import enum
import ipaddress
import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, NamedTuple

from robot_common.counters import EventCounters

from . import at_commands as at
from . import navdata as nd
from .navdata import DroneState

NAVDATA_WAKEUP = b'\x01\x00\x00\x00'


class LinkPhase(enum.StrEnum):
    """Bring-up phase of a session (module docstring)."""

    CLOSED = 'closed'  # not started, or closed
    WAITING = 'waiting'  # wake-up sent, no navdata yet
    BOOTSTRAP = 'bootstrap'  # navdata seen, configuration queued
    CONFIGURING = 'configuring'  # CONFIG / ACK handshake in progress
    RUNNING = 'running'  # configured, streaming


class LinkPort(enum.StrEnum):
    """The drone's UDP port a datagram is for."""

    AT = 'at'  # 5556: AT commands
    NAVDATA = 'navdata'  # 5554: the wake-up (navdata comes back from this port)


class Datagram(NamedTuple):
    """One datagram the session wants sent."""

    port: LinkPort
    data: bytes


@dataclass
class LinkConfig:
    drone_ip: str = '192.168.1.1'
    at_port: int = 5556
    navdata_port: int = 5554
    local_ip: str = ''  # '' = any interface
    navdata_demo: bool = True  # True: 15 Hz demo navdata; False: full navdata (~200 Hz)
    navdata_options: int = 0  # full mode option mask (0 = leave the drone's setting)
    command_period: float = 0.03  # s, §2.6
    navdata_timeout: float = 0.5  # s without valid navdata → link lost, re-trigger
    ack_timeout: float = 0.5  # s waiting for bit 6 before re-sending a CONFIG
    emergency_hold: float = 1.0  # s REF bit 8 is held at most while waiting for bit 31 to change
    control_vz_max: float = 0.7  # m/s   → control:control_vz_max (mm/s)
    euler_angle_max: float = 0.21  # rad   → control:euler_angle_max
    control_yaw: float = 1.75  # rad/s → control:control_yaw
    altitude_max: float = 3.0  # m     → control:altitude_max (mm)
    altitude_min: float = 0.05  # m     → control:altitude_min (mm)
    outdoor: bool = False
    config_ids: tuple = ()  # (session, profile, application) → CONFIG_IDS before each CONFIG

    def validate(self) -> None:
        """Raise ValueError (one line) for any value the drone or the link cannot use."""
        try:
            dotted = isinstance(ipaddress.ip_address(self.drone_ip), ipaddress.IPv4Address)
        except ValueError:
            dotted = False
        if not dotted:  # replies are matched against the numeric source address
            raise ValueError(f'drone_ip must be a dotted IPv4 address, got {self.drone_ip!r}')
        checks = [
            (0.2 <= self.control_vz_max <= 2.0, 'control_vz_max must lie in [0.2, 2.0] m/s'),
            (0.0 < self.euler_angle_max <= 0.52, 'euler_angle_max must lie in (0, 0.52] rad'),
            (0.7 <= self.control_yaw <= 6.11, 'control_yaw must lie in [0.7, 6.11] rad/s'),
            (0.0 < self.altitude_min < self.altitude_max, 'altitude limits must satisfy 0 < min < max'),
            (0.005 <= self.command_period <= 1.0, 'command_period must lie in [0.005, 1.0] s'),
            (self.navdata_timeout > 0 and self.ack_timeout > 0, 'timeouts must be positive'),
            (0 < self.at_port < 65536 and 0 < self.navdata_port < 65536, 'ports must be 1..65535'),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(message)
        if self.config_ids:
            if len(self.config_ids) != 3:
                raise ValueError('config_ids must be three ids "session,profile,application"')
            try:
                at.config_ids(*self.config_ids)
            except at.ATError as exc:
                raise ValueError(f'config_ids: {exc}') from None

    def configuration(self) -> list[tuple[str, object]]:
        """The CONFIG keys sent at bring-up, in order (navdata mode first)."""
        items: list[tuple[str, object]] = [('general:navdata_demo', self.navdata_demo)]
        if not self.navdata_demo and self.navdata_options:
            items.append(('general:navdata_options', int(self.navdata_options)))
        items += [
            ('control:outdoor', self.outdoor),
            ('control:control_vz_max', int(round(self.control_vz_max * 1000.0))),
            ('control:euler_angle_max', round(self.euler_angle_max, 4)),
            ('control:control_yaw', round(self.control_yaw, 4)),
            ('control:altitude_max', int(round(self.altitude_max * 1000.0))),
            ('control:altitude_min', int(round(self.altitude_min * 1000.0))),
        ]
        return items


class LinkStats(EventCounters):
    """Counters of a session and its socket shell (published in /diagnostics, these names)."""

    NAMES = (
        'navdata_received',  # navdata packets accepted
        'stale_dropped',  # ... dropped by the sequence filter (late, duplicated)
        'checksum_errors',  # ... dropped: bad checksum
        'decode_errors',  # ... dropped: malformed
        'foreign_dropped',  # datagrams from an address other than the drone's
        'retriggers',  # wake-ups re-sent after a navdata timeout
        'link_losses',  # up → lost transitions
        'watchdog_reports',  # navdata packets with COM_WATCHDOG set
        'comwdg_sent',  # AT*COMWDG answers
        'datagrams_sent',  # command datagrams the socket took (shell)
        'send_errors',  # ... it refused: no route, buffer full (shell)
        'config_retries',  # CONFIGs re-sent after ack_timeout
        'bootstrap_restarts',  # a running drone went back to bootstrap (rebooted)
    )


@dataclass
class _ConfigStep:
    key: str
    value: object
    sent_at: float | None = None
    acked: bool = False


class ArdroneSession:
    """Socket-free AT/navdata client state (module docstring). Every method that depends on time
    takes ``now`` (monotonic seconds); none blocks or does I/O."""

    def __init__(self, config: LinkConfig):
        """Validate ``config`` (one-line ValueError) and start CLOSED."""
        config.validate()
        self.config = config
        self.encoder = at.ATEncoder()
        self.sequence = nd.SequenceFilter()
        self.stats = LinkStats()
        self.phase = LinkPhase.CLOSED
        self.link_up = False
        self.last_navdata: nd.Navdata | None = None
        self.last_navdata_time: float | None = None
        self.drone_state = 0
        # command state
        self.fly = False
        self.motion = (0.0, 0.0, 0.0, 0.0)  # roll, pitch, gaz, yaw fractions
        self.progressive = False  # False = auto-hover
        self._emergency_requested = False  # toggle asked for, bit 8 not raised yet
        self._emergency_request_at: float | None = None
        self._emergency_state_at_request = False
        self._select_clear_refs = 2
        self._select_raised = False
        self._oneshots: deque[at.ATCommand] = deque()  # ftrim, calib, ctrl 4, ...
        self._config: deque[_ConfigStep] = deque()
        self._ctrl_ack_pending = False
        self._last_send: float | None = None
        self._ref_low_sent = False  # a REF without bit 9 went out since fly was last cleared
        self._last_trigger: float | None = None
        self._comwdg_due = False
        self.listeners: list[Callable[[nd.Navdata], None]] = []

    # --- public state --------------------------------------------------------------------------

    @property
    def last_send(self) -> float | None:
        """Time of the last command datagram (``None`` before the first)."""
        return self._last_send

    @property
    def last_trigger(self) -> float | None:
        """Time of the last wake-up (session start or re-trigger; ``None`` before the first)."""
        return self._last_trigger

    @property
    def emergency(self) -> bool:
        """The drone reports its emergency state (bit 31)."""
        return bool(self.drone_state & DroneState.EMERGENCY)

    @property
    def flying(self) -> bool:
        """The drone reports flying (bit 0)."""
        return bool(self.drone_state & DroneState.FLY)

    @property
    def emergency_pending(self) -> bool:
        """An emergency toggle is requested and the drone's emergency bit has not changed yet."""
        return self._emergency_requested or self._emergency_request_at is not None

    @property
    def pending_configuration(self) -> int:
        """CONFIG keys not acknowledged yet (including the one in flight)."""
        return len(self._config)

    @property
    def drone_navdata_address(self) -> tuple[str, int]:
        """The only source address navdata is accepted from."""
        return (self.config.drone_ip, self.config.navdata_port)

    def navdata_age(self, now: float) -> float:
        """Seconds since the last accepted navdata (``inf`` before the first)."""
        return math.inf if self.last_navdata_time is None else now - self.last_navdata_time

    def command_due(self, now: float) -> bool:
        """True when a periodic command datagram is due at ``now``."""
        return self._last_send is None or now - self._last_send >= self.config.command_period

    # --- user commands -------------------------------------------------------------------------

    def takeoff(self) -> None:
        """Command flight (REF bit 9). The bit rises only after one REF with it low has gone out
        since the last land, because the drone takes off on a rising edge."""
        self.fly = True

    def land(self) -> None:
        """Command landed (REF bit 9 low)."""
        self.fly = False
        self._ref_low_sent = False

    def toggle_emergency(self) -> None:
        """Raise REF bit 8 until the drone's emergency bit changes, at most ``emergency_hold`` s
        from the first datagram carrying it (SDK behaviour, §2.4); also commands landed."""
        self._emergency_requested = True
        self._emergency_request_at = None
        self._emergency_state_at_request = self.emergency
        self._select_raised = False
        self.land()

    def set_motion(self, roll: float, pitch: float, gaz: float, yaw: float) -> None:
        """Progressive command, fractions in [-1, 1] (clamped); raises ValueError for a
        non-finite value (the previous command stays)."""
        values = []
        for name, v in (('roll', roll), ('pitch', pitch), ('gaz', gaz), ('yaw', yaw)):
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f'{name} must be finite, got {v!r}')
            values.append(min(1.0, max(-1.0, v)))
        self.motion = (values[0], values[1], values[2], values[3])
        self.progressive = True

    def hover(self) -> None:
        """Auto-hover (PCMD flag 0)."""
        self.motion = (0.0, 0.0, 0.0, 0.0)
        self.progressive = False

    def flat_trim(self) -> None:
        self._oneshots.append(at.ftrim())

    def calibrate_magnetometer(self) -> None:
        self._oneshots.append(at.calib(at.CalibrationDevice.MAGNETOMETER))

    def request_config_dump(self) -> None:
        self._oneshots.append(at.ctrl(at.CtrlMode.CFG_GET))

    def configure(self, key: str, value: object) -> None:
        """Queue one CONFIG (sent after the ones in flight, each waiting for its ACK); raises
        :class:`~ardrone_driver.at_commands.ATError` for a key or value the drone cannot take."""
        at.config(key, value)  # validate now, not in a timer callback
        self._config.append(_ConfigStep(key, value))

    # --- session -------------------------------------------------------------------------------

    def start(self, now: float) -> Datagram:
        """(Re-)trigger navdata and restart AT numbering at 1 (§1.1, §2.2, §2.6); returns the
        wake-up datagram to send to the navdata port."""
        self.encoder.reset()
        self.sequence.reset()
        self.phase = LinkPhase.WAITING
        self._ctrl_ack_pending = False
        for step in self._config:
            step.sent_at = None
            step.acked = False
        self._last_trigger = now
        return Datagram(LinkPort.NAVDATA, NAVDATA_WAKEUP)

    def stop(self) -> None:
        """End the session (CLOSED, link down); :meth:`start` begins a new one."""
        self.phase = LinkPhase.CLOSED
        self.link_up = False

    def outgoing(self, now: float, force: bool = False) -> list[Datagram]:
        """What to send at ``now``: a wake-up when navdata has been missing for
        ``navdata_timeout`` (the link is then lost), and the command datagram(s) when one is due
        (or at once with ``force``). Empty when CLOSED or nothing is due."""
        if self.phase == LinkPhase.CLOSED:
            return []
        out: list[Datagram] = []
        reference = self.last_navdata_time if self.last_navdata_time is not None else self._last_trigger
        if reference is not None and now - reference > self.config.navdata_timeout:
            if self.link_up:
                self.link_up = False
                self.stats.count('link_losses')
            if self._last_trigger is None or now - self._last_trigger >= self.config.navdata_timeout:
                self.stats.count('retriggers')
                out.append(self.start(now))
        if force or self.command_due(now):
            out.extend(Datagram(LinkPort.AT, data) for data in self.encoder.datagrams(self.next_commands(now)))
            self._last_send = now
        return out

    # --- navdata -------------------------------------------------------------------------------

    def handle_navdata(self, data: bytes, addr: tuple, now: float) -> nd.Navdata | None:
        """One navdata datagram from ``addr`` received at ``now``: the accepted packet, or None
        when it is dropped (foreign source, bad checksum, malformed, stale; each counted)."""
        if (addr[0], addr[1]) != self.drone_navdata_address:
            self.stats.count('foreign_dropped')
            return None
        try:
            packet = nd.decode(data)
        except nd.ChecksumMismatch:
            self.stats.count('checksum_errors')
            return None
        except nd.NavdataError:
            self.stats.count('decode_errors')
            return None
        if not self.sequence.accept(packet.sequence):
            self.stats.count('stale_dropped')
            return None
        self.stats.count('navdata_received')
        self.last_navdata = packet
        self.last_navdata_time = now
        self.drone_state = packet.state
        self.link_up = True
        self._on_state(packet)
        for listener in self.listeners:
            listener(packet)
        return packet

    def _on_state(self, packet: nd.Navdata) -> None:
        state = packet.state
        if state & DroneState.COM_WATCHDOG:
            self.stats.count('watchdog_reports')
            if not state & DroneState.NAVDATA_BOOTSTRAP:
                self._comwdg_due = True
        if state & DroneState.NAVDATA_BOOTSTRAP:
            if self.phase in (LinkPhase.WAITING, LinkPhase.RUNNING):
                if self.phase == LinkPhase.RUNNING:
                    self.stats.count('bootstrap_restarts')
                self.phase = LinkPhase.BOOTSTRAP
                self._queue_bringup()
        elif self.phase == LinkPhase.WAITING:
            # The drone already left bootstrap (e.g. the driver restarted): configure anyway.
            self.phase = LinkPhase.BOOTSTRAP
            self._queue_bringup()
        step = self._config[0] if self._config else None
        if step is not None and step.sent_at is not None and not step.acked and state & DroneState.COMMAND:
            step.acked = True
            self._ctrl_ack_pending = True
        if self._ctrl_ack_pending and not state & DroneState.COMMAND:
            self._ctrl_ack_pending = False
            if step is not None and step.acked:
                self._config.popleft()
        if (
            self.phase in (LinkPhase.BOOTSTRAP, LinkPhase.CONFIGURING)
            and not self._config
            and not self._ctrl_ack_pending
        ):
            self.phase = LinkPhase.RUNNING
        if self._emergency_request_at is not None:
            if bool(state & DroneState.EMERGENCY) != self._emergency_state_at_request:
                self._emergency_request_at = None
                self._select_raised = False

    def _queue_bringup(self) -> None:
        """Queue the bring-up configuration, keeping user requests that were not sent yet."""
        existing = [(s.key, s.value) for s in self._config if s.sent_at is None]
        self._config.clear()
        self._ctrl_ack_pending = False
        bringup = self.config.configuration()
        keys = {k for k, _ in bringup}
        self._config.extend(_ConfigStep(k, v) for k, v in bringup)
        self._config.extend(_ConfigStep(k, v) for k, v in existing if k not in keys)

    # --- commands ------------------------------------------------------------------------------

    def next_commands(self, now: float) -> list[at.ATCommand]:
        """The commands of the datagram sent at ``now``, in order (REF, PCMD, COMWDG, one-shots,
        configuration step). Advances the session as sending them does (edges, one-shots, the
        CONFIG in flight), so call it once per datagram."""
        cmds: list[at.ATCommand] = []
        emergency_bit = False
        if self._emergency_requested:
            self._emergency_requested = False
            self._emergency_request_at = now
        if self._emergency_request_at is not None:
            if now - self._emergency_request_at > self.config.emergency_hold:
                self._emergency_request_at = None
            elif self._select_raised or self._select_clear_refs >= 2:
                # The drone toggles on a rising edge of bit 8: it must have seen it low first.
                emergency_bit = True
        self._select_raised = emergency_bit
        self._select_clear_refs = 0 if emergency_bit else self._select_clear_refs + 1
        if self.link_up or emergency_bit:
            # No REF while navdata is lost: a drone that rebooted meanwhile would take off on
            # the first REF with bit 9 before the driver could see it landed; one that still
            # flies keeps its state (the drone latches REF), and PCMD below holds it in hover.
            takeoff = self.fly and self._ref_low_sent and not emergency_bit
            cmds.append(at.ref(takeoff=takeoff, emergency=emergency_bit))
            if not takeoff:
                self._ref_low_sent = True
        if self.link_up and self.progressive:
            cmds.append(at.pcmd(*self.motion))
        else:
            cmds.append(at.hover())  # navdata lost or no motion → hold position
        if self._comwdg_due:
            cmds.append(at.comwdg())
            self.stats.count('comwdg_sent')
            self._comwdg_due = False
        while self._oneshots:
            cmds.append(self._oneshots.popleft())
        if self.link_up:
            cmds.extend(self._config_commands(now))
        return cmds

    def _config_commands(self, now: float) -> list[at.ATCommand]:
        if self._ctrl_ack_pending:
            return [at.ctrl(at.CtrlMode.ACK)]
        if not self._config:
            return []
        step = self._config[0]
        if step.sent_at is None and self.drone_state & DroneState.COMMAND:
            # A stale ACK from an earlier request: clear it first (SDK, §1.1 step 4).
            return [at.ctrl(at.CtrlMode.ACK)]
        if step.sent_at is None or (not step.acked and now - step.sent_at > self.config.ack_timeout):
            if step.sent_at is not None:
                self.stats.count('config_retries')
            step.sent_at = now
            out = []
            if self.config.config_ids:
                out.append(at.config_ids(*self.config.config_ids))
            out.append(at.config(step.key, step.value))
            if self.phase == LinkPhase.BOOTSTRAP:
                self.phase = LinkPhase.CONFIGURING
            return out
        return []

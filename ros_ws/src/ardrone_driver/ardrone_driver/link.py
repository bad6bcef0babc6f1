"""Host side of the AR.Drone UDP link: bring-up, periodic commands, watchdog, navdata supervision
(docs/protocols/ardrone2.md §1.1, §2.6, §3.2).

:class:`ArdroneLink` owns two non-blocking UDP sockets and no thread. The owner calls
:meth:`ArdroneLink.poll` (drain navdata) and :meth:`ArdroneLink.tick` (send the periodic command
datagram, advance the handshake, detect navdata loss) from timers; neither ever blocks.

Bring-up: wake-up datagram to 5554 → bootstrap navdata (state bit 11) → ``AT*CONFIG
general:navdata_demo`` → wait for the ACK bit 6 → ``AT*CTRL=n,5,0`` until bit 6 clears → next
configuration key (one in flight at a time) → running. Every ~30 ms one datagram carries
``AT*REF`` + ``AT*PCMD`` (+ ``AT*COMWDG`` when the drone reports bit 30, + the pending
configuration step). No valid navdata for ``navdata_timeout`` → the link is lost: re-send the
wake-up, restart the AT numbering at 1 (the drone drops a client after 2 s and expects 1 again),
reset the navdata sequence filter, redo the configuration when bootstrap navdata reappears.
"""

from __future__ import annotations

import enum
import errno
import math
import socket
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable

from . import at_commands as at
from . import navdata as nd
from .navdata import DroneState

NAVDATA_WAKEUP = b'\x01\x00\x00\x00'


class LinkPhase(enum.StrEnum):
    """Bring-up phase of :class:`ArdroneLink` (module docstring)."""

    CLOSED = 'closed'            # no sockets
    WAITING = 'waiting'          # wake-up sent, no navdata yet
    BOOTSTRAP = 'bootstrap'      # navdata seen, configuration queued
    CONFIGURING = 'configuring'  # CONFIG / ACK handshake in progress
    RUNNING = 'running'          # configured, streaming


@dataclass
class LinkConfig:
    drone_ip: str = '192.168.1.1'
    at_port: int = 5556
    navdata_port: int = 5554
    local_ip: str = ''                # '' = any interface
    navdata_demo: bool = True         # True: 15 Hz demo navdata; False: full navdata (~200 Hz)
    navdata_options: int = 0          # full mode option mask (0 = leave the drone's setting)
    command_period: float = 0.03      # s, §2.6
    navdata_timeout: float = 0.5      # s without valid navdata → link lost, re-trigger
    ack_timeout: float = 0.5          # s waiting for bit 6 before re-sending a CONFIG
    emergency_hold: float = 1.0       # s REF bit 8 is held at most while waiting for bit 31 to change
    control_vz_max: float = 0.7       # m/s   → control:control_vz_max (mm/s)
    euler_angle_max: float = 0.21     # rad   → control:euler_angle_max
    control_yaw: float = 1.75         # rad/s → control:control_yaw
    altitude_max: float = 3.0         # m     → control:altitude_max (mm)
    altitude_min: float = 0.05        # m     → control:altitude_min (mm)
    outdoor: bool = False
    config_ids: tuple = ()            # (session, profile, application) → CONFIG_IDS before each CONFIG

    def validate(self) -> None:
        """Raise ValueError (one line) for any value the drone or the link cannot use."""
        try:
            socket.inet_aton(self.drone_ip)
            dotted = self.drone_ip.count('.') == 3
        except OSError:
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


@dataclass
class LinkStats:
    navdata_received: int = 0
    stale_dropped: int = 0
    checksum_errors: int = 0
    decode_errors: int = 0
    foreign_dropped: int = 0
    retriggers: int = 0
    link_losses: int = 0
    watchdog_reports: int = 0       # navdata packets with COM_WATCHDOG set
    comwdg_sent: int = 0
    datagrams_sent: int = 0
    send_errors: int = 0
    config_retries: int = 0
    bootstrap_restarts: int = 0


@dataclass
class _ConfigStep:
    key: str
    value: object
    sent_at: float | None = None
    acked: bool = False


class ArdroneLink:
    """Non-blocking AT/navdata client. ``clock`` is injectable for tests (monotonic seconds)."""

    def __init__(self, config: LinkConfig, clock: Callable[[], float] = time.monotonic,
                 transport: Callable[[str, bytes], None] | None = None):
        """``transport(port, data)`` (``port`` 'at' or 'navdata') replaces the sockets when given:
        the session then runs without a network (lock-step tests, fuzzing)."""
        config.validate()
        self.transport = transport
        self.config = config
        self.clock = clock
        self.encoder = at.ATEncoder()
        self.sequence = nd.SequenceFilter()
        self.stats = LinkStats()
        self.at_sock: socket.socket | None = None
        self.nav_sock: socket.socket | None = None
        self.phase = LinkPhase.CLOSED
        self.link_up = False
        self.last_navdata: nd.Navdata | None = None
        self.last_navdata_time: float | None = None
        self.drone_state = 0
        # command state
        self.fly = False
        self.motion = (0.0, 0.0, 0.0, 0.0)   # roll, pitch, gaz, yaw fractions
        self.progressive = False             # False = auto-hover
        self._emergency_request_at: float | None = None
        self._emergency_state_at_request = False
        self._select_clear_refs = 2
        self._select_raised = False
        self._oneshots: deque = deque()      # ftrim, calib, ctrl 4, ...
        self._config: deque[_ConfigStep] = deque()
        self._ctrl_ack_pending = False
        self._last_send: float | None = None
        self._ref_low_sent = False           # a REF without bit 9 went out since fly was last cleared
        self._unconnected: set[int] = set()  # socket fds not (yet) connected to the drone
        self._last_trigger: float | None = None
        self._comwdg_due = False
        self.listeners: list[Callable[[nd.Navdata], None]] = []

    # --- sockets -----------------------------------------------------------------------------

    def open(self) -> None:
        """Open both sockets, connected to the drone's ports, and send the first wake-up."""
        if self.transport is None:
            self.at_sock = self._udp_socket(self.config.at_port)
            self.nav_sock = self._udp_socket(self.config.navdata_port)
        now = self.clock()
        self._start_session(now)

    def _udp_socket(self, port: int) -> socket.socket:
        """A non-blocking UDP socket, connected to ``drone_ip:port`` when a route exists."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setblocking(False)
        sock.bind((self.config.local_ip, 0))
        self._connect(sock, port)
        return sock

    def _connect(self, sock: socket.socket, port: int) -> bool:
        """connect() ``sock`` to the drone: the kernel then discards datagrams from any other
        source, so a foreign flood cannot crowd the drone's datagrams out of the receive queue.
        Without a route yet (not on the drone's Wi-Fi) the socket stays unconnected, the address
        filter in :meth:`handle_navdata` applies, and the next re-trigger tries again."""
        try:
            sock.connect((self.config.drone_ip, port))
        except OSError:
            self._unconnected.add(sock.fileno())
            return False
        self._unconnected.discard(sock.fileno())
        return True

    def close(self) -> None:
        for sock in (self.at_sock, self.nav_sock):
            if sock is not None:
                sock.close()
        self.at_sock = self.nav_sock = None
        self._unconnected.clear()
        self.phase = LinkPhase.CLOSED
        self.link_up = False

    @property
    def drone_navdata_address(self) -> tuple[str, int]:
        return (self.config.drone_ip, self.config.navdata_port)

    def _sendto(self, sock, data: bytes, port: int) -> bool:
        if self.transport is not None:
            self.transport('navdata' if data == NAVDATA_WAKEUP else 'at', data)
            return True
        try:
            if sock.fileno() in self._unconnected:
                sock.sendto(data, (self.config.drone_ip, port))
            else:
                sock.send(data)  # connected to (drone_ip, port)
            return True
        except OSError as exc:
            if exc.errno not in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED, errno.ENETUNREACH,
                                 errno.EHOSTUNREACH):
                raise
            self.stats.send_errors += 1
            return False

    # --- user commands -------------------------------------------------------------------------

    def takeoff(self) -> None:
        """Command flight (REF bit 9). The bit rises only after one REF with it low has gone out
        since the last land, because the drone takes off on a rising edge."""
        self.fly = True

    def land(self) -> None:
        self.fly = False
        self._ref_low_sent = False

    @property
    def last_send(self) -> float | None:
        """Time of the last command datagram (``None`` before the first)."""
        return self._last_send

    def toggle_emergency(self) -> None:
        """Raise REF bit 8 until the drone's emergency bit changes (SDK behaviour, §2.4)."""
        self._emergency_request_at = self.clock()
        self._emergency_state_at_request = bool(self.drone_state & DroneState.EMERGENCY)
        self._select_raised = False
        self.land()

    def set_motion(self, roll: float, pitch: float, gaz: float, yaw: float) -> None:
        """Progressive command, fractions in [-1, 1] (clamped; NaN rejected)."""
        values = []
        for name, v in (('roll', roll), ('pitch', pitch), ('gaz', gaz), ('yaw', yaw)):
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f'{name} must be finite, got {v!r}')
            values.append(min(1.0, max(-1.0, v)))
        self.motion = (values[0], values[1], values[2], values[3])
        self.progressive = True

    def hover(self) -> None:
        self.motion = (0.0, 0.0, 0.0, 0.0)
        self.progressive = False

    def flat_trim(self) -> None:
        self._oneshots.append(at.ftrim())

    def calibrate_magnetometer(self) -> None:
        self._oneshots.append(at.calib(at.CalibrationDevice.MAGNETOMETER))

    def request_config_dump(self) -> None:
        self._oneshots.append(at.ctrl(at.CtrlMode.CFG_GET))

    def configure(self, key: str, value) -> None:
        """Queue one CONFIG (sent after the ones in flight, each waiting for its ACK)."""
        at.config(key, value)  # validate now, not in a timer callback
        self._config.append(_ConfigStep(key, value))

    # --- status --------------------------------------------------------------------------------

    @property
    def emergency(self) -> bool:
        return bool(self.drone_state & DroneState.EMERGENCY)

    @property
    def flying(self) -> bool:
        return bool(self.drone_state & DroneState.FLY)

    @property
    def pending_configuration(self) -> int:
        return len(self._config)

    # --- navdata -------------------------------------------------------------------------------

    def poll(self, max_packets: int = 64) -> list[nd.Navdata]:
        """Drain the navdata socket; returns the accepted packets in arrival order."""
        accepted: list[nd.Navdata] = []
        if self.nav_sock is None:
            return accepted
        for _ in range(max_packets):
            try:
                data, addr = self.nav_sock.recvfrom(8192)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # ICMP from a previous send to a closed port
                continue
            now = self.clock()
            packet = self.handle_navdata(data, addr, now)
            if packet is not None:
                accepted.append(packet)
        return accepted

    def handle_navdata(self, data: bytes, addr, now: float) -> nd.Navdata | None:
        if (addr[0], addr[1]) != self.drone_navdata_address:
            self.stats.foreign_dropped += 1
            return None
        try:
            packet = nd.decode(data)
        except nd.ChecksumMismatch:
            self.stats.checksum_errors += 1
            return None
        except nd.NavdataError:
            self.stats.decode_errors += 1
            return None
        if not self.sequence.accept(packet.sequence):
            self.stats.stale_dropped += 1
            return None
        self.stats.navdata_received += 1
        self.last_navdata = packet
        self.last_navdata_time = now
        self.drone_state = packet.state
        if not self.link_up:
            self.link_up = True
        self._on_state(packet, now)
        for listener in self.listeners:
            listener(packet)
        return packet

    def _on_state(self, packet: nd.Navdata, now: float) -> None:
        state = packet.state
        if state & DroneState.COM_WATCHDOG:
            self.stats.watchdog_reports += 1
            if not state & DroneState.NAVDATA_BOOTSTRAP:
                self._comwdg_due = True
        if state & DroneState.NAVDATA_BOOTSTRAP:
            if self.phase in (LinkPhase.WAITING, LinkPhase.RUNNING):
                if self.phase == LinkPhase.RUNNING:
                    self.stats.bootstrap_restarts += 1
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
        if (self.phase in (LinkPhase.BOOTSTRAP, LinkPhase.CONFIGURING) and not self._config
                and not self._ctrl_ack_pending):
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

    def _start_session(self, now: float) -> None:
        """(Re-)trigger navdata and restart AT numbering at 1 (§1.1, §2.2, §2.6)."""
        self.encoder.reset()
        self.sequence.reset()
        self.phase = LinkPhase.WAITING
        self._ctrl_ack_pending = False
        for step in self._config:
            step.sent_at = None
            step.acked = False
        self._last_trigger = now
        for sock, port in ((self.at_sock, self.config.at_port), (self.nav_sock, self.config.navdata_port)):
            if sock is not None and sock.fileno() in self._unconnected:
                self._connect(sock, port)
        if self.nav_sock is not None or self.transport is not None:
            self._sendto(self.nav_sock, NAVDATA_WAKEUP, self.config.navdata_port)

    # --- periodic ------------------------------------------------------------------------------

    def navdata_age(self, now: float | None = None) -> float:
        now = self.clock() if now is None else now
        return math.inf if self.last_navdata_time is None else now - self.last_navdata_time

    def tick(self, now: float | None = None, force: bool = False) -> bytes | None:
        """Send the periodic command datagram when due (or now, with ``force``); supervise navdata.

        Returns the datagram sent, if any.
        """
        now = self.clock() if now is None else now
        if self.at_sock is None and (self.transport is None or self.phase == LinkPhase.CLOSED):
            return None
        reference = self.last_navdata_time if self.last_navdata_time is not None else self._last_trigger
        if reference is not None and now - reference > self.config.navdata_timeout:
            if self.link_up:
                self.link_up = False
                self.stats.link_losses += 1
            if self._last_trigger is None or now - self._last_trigger >= self.config.navdata_timeout:
                self.stats.retriggers += 1
                self._start_session(now)
        if not force and self._last_send is not None and now - self._last_send < self.config.command_period:
            return None
        datagrams = self.encoder.datagrams(self._commands(now))
        for data in datagrams:
            if self._sendto(self.at_sock, data, self.config.at_port):
                self.stats.datagrams_sent += 1
        self._last_send = now
        return b''.join(datagrams)

    def _commands(self, now: float) -> list[at.ATCommand]:
        cmds: list[at.ATCommand] = []
        emergency_bit = False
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
            self.stats.comwdg_sent += 1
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
                self.stats.config_retries += 1
            step.sent_at = now
            out = []
            if self.config.config_ids:
                out.append(at.config_ids(*self.config.config_ids))
            out.append(at.config(step.key, step.value))
            if self.phase == LinkPhase.BOOTSTRAP:
                self.phase = LinkPhase.CONFIGURING
            return out
        return []

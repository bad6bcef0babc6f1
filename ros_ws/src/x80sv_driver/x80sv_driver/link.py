"""UDP session with the robot's WiFi module (spec §1, §7, §8), polled from a timer; never blocks.

* The host sends first: the opening handshake is ``FF [01]`` followed by the caller's setup frames
  (sensor usage, control mode, PID, resume) and the stream requests 123/125/124 with LEN 0.
* A heartbeat ``FF [01]`` goes out every ``keepalive_period`` (DrRobotSDK: 100 ms).
* Robot system packets with codes in ``ack_codes`` (default 0, 2, 3 — Dr Robot's and DrRobotSDK's
  union minus ACK itself, so no ping-pong) are answered with ``FF [01]``.
* The link is *up* while verified packets arrive; no packet for ``link_timeout`` (Dr Robot's
  ``COMM_LOST_TH``: 2 s) → *down*; then the socket is reopened and the handshake repeated with
  exponential back-off (``backoff_initial`` doubling to ``backoff_max``). Before the first packet
  the state is *connecting* and the handshake is retried on the same schedule. Heartbeats keep
  going between attempts, so a robot that comes back is noticed within one heartbeat; the setup
  frames are repeated whenever the link comes up (the robot may have rebooted).
* The socket is ``connect()``-ed to ``robot_ip:robot_port``: the kernel then discards datagrams
  from any other address before they reach the receive queue, so a foreign flood cannot crowd
  the robot's packets out of it. What still arrives from another address (nothing, on Linux) is
  counted as ``foreign_datagrams`` and dropped. A connected socket also reports ICMP "port
  unreachable" as a receive error (counted in ``receive_errors``).
"""

from __future__ import annotations

import socket
import time
from collections import Counter
from enum import Enum

from robot_common.counters import EventCounters
from robot_common.validation import require_numbers

from . import protocol as p
from .framing import StreamDecoder

MAX_DATAGRAMS_PER_POLL = 256
DEFAULT_STREAMS = (p.DID.MOTOR_SENSOR, p.DID.STANDARD_SENSOR, p.DID.CUSTOM_SENSOR)


class LinkCounters(EventCounters):
    """Events of a :class:`RobotLink` (the driver publishes some of them in /diagnostics):
    ``connect_errors`` (``connect()`` refused, e.g. no route yet: sendto/recvfrom still work),
    ``handshakes`` (opening handshakes sent, first and reconnections), ``send_skipped`` (no socket),
    ``send_errors`` (the socket refused a datagram), ``datagrams_out``, ``link_up`` and ``link_lost``
    (transitions), ``keepalives`` (heartbeats sent), ``receive_errors`` (e.g. ICMP port
    unreachable), ``foreign_datagrams`` (from another address, dropped), ``datagrams_in``."""

    NAMES = (
        'connect_errors handshakes send_skipped send_errors datagrams_out link_up link_lost keepalives '
        'receive_errors foreign_datagrams datagrams_in'
    )


class LinkState(str, Enum):
    CONNECTING = 'connecting'
    UP = 'up'
    DOWN = 'down'


class RobotLink:
    def __init__(
        self,
        robot_ip: str = '192.168.0.201',
        robot_port: int = 10001,
        *,
        link_timeout: float = 2.0,
        keepalive_period: float = 0.1,
        backoff_initial: float = 0.5,
        backoff_max: float = 5.0,
        setup_frames=(),
        streams=DEFAULT_STREAMS,
        ack_codes=(p.SystemCode.PING, p.SystemCode.URGENT_DATA, p.SystemCode.SKIP_PACKET),
        clock=time.monotonic,
    ):
        if not 0 < int(robot_port) < 65536:
            raise ValueError(f'robot_port {robot_port} outside 1…65535')
        timing = {
            'link_timeout': link_timeout,
            'keepalive_period': keepalive_period,
            'backoff_initial': backoff_initial,
            'backoff_max': backoff_max,
        }
        require_numbers(timing, 0.0, low_open=True, unit='seconds')
        self.robot_ip = socket.gethostbyname(robot_ip)
        self.robot_port = int(robot_port)
        self.address = (self.robot_ip, self.robot_port)
        self.link_timeout = float(link_timeout)
        self.keepalive_period = float(keepalive_period)
        self.backoff_initial = float(backoff_initial)
        self.backoff_max = max(float(backoff_max), self.backoff_initial)
        self.setup_frames = list(setup_frames)
        self.streams = tuple(streams)
        self.ack_codes = frozenset(int(c) for c in ack_codes)
        self.clock = clock
        self.decoder = StreamDecoder(accept_rids={p.RID_HOST})
        self.state = LinkState.CONNECTING
        self.stats = LinkCounters()
        self.received_by_did: Counter[int] = Counter()  # verified packets, by their DID on the wire
        self.events: list[tuple[float, str]] = []
        self.sock: socket.socket | None = None
        self._connected = False
        self.last_rx: float | None = None
        self.last_tx = -float('inf')
        self._backoff = self.backoff_initial
        self._next_attempt = 0.0

    # ------------------------------------------------------------------ session
    def open(self, now: float | None = None):
        """Open the socket and send the handshake (also the reconnection step)."""
        now = self.clock() if now is None else now
        self._close_socket()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        try:
            self.sock.connect(self.address)  # UDP: no packet sent, only the kernel's filter set
            self._connected = True
        except OSError:
            self._connected = False
            self.stats.count('connect_errors')  # e.g. no route yet: sendto/recvfrom still work
        self.decoder.reset()
        self.stats.count('handshakes')
        for frame in self.handshake_frames():
            self.send(frame, now)
        self._next_attempt = now + self._backoff
        self._backoff = min(self._backoff * 2.0, self.backoff_max)

    def handshake_frames(self) -> list[bytes]:
        return [p.ack()] + self.setup_frames + [p.stream_request(did) for did in self.streams]

    def close(self, farewell=()):
        """Send ``farewell`` frames (stop, suspend, stream stops) and close the socket."""
        for frame in farewell:
            self.send(frame)
        self._close_socket()

    def _close_socket(self):
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    @property
    def up(self) -> bool:
        return self.state == LinkState.UP

    # ------------------------------------------------------------------ I/O
    def send(self, frame: bytes, now: float | None = None) -> bool:
        if self.sock is None:
            self.stats.count('send_skipped')
            return False
        try:
            if self._connected:
                self.sock.send(frame)
            else:
                self.sock.sendto(frame, self.address)
        except OSError:
            self.stats.count('send_errors')
            return False
        self.stats.count('datagrams_out')
        self.last_tx = self.clock() if now is None else now
        return True

    def poll(self, now: float | None = None) -> list[p.Packet]:
        """Read what is waiting, run keep-alive and link supervision; returns verified packets."""
        now = self.clock() if now is None else now
        if self.sock is None:
            self.open(now)
        packets = self._read(now)
        if packets:
            self.last_rx = now
            if self.state != LinkState.UP:
                self.state = LinkState.UP
                self._backoff = self.backoff_initial
                self.events.append((now, 'up'))
                self.stats.count('link_up')
                # the robot may have rebooted while the link was down: repeat the (idempotent) setup
                for frame in self.handshake_frames()[1:]:
                    self.send(frame, now)
            for pk in packets:
                self.received_by_did[pk.did] += 1
                if pk.did == p.DID.SYSTEM and pk.data and pk.data[0] in self.ack_codes:
                    self.send(p.ack(), now)
        elif self.state == LinkState.UP and self.last_rx is not None and now - self.last_rx > self.link_timeout:
            self.state = LinkState.DOWN
            self.events.append((now, 'down'))
            self.stats.count('link_lost')
            self._backoff = self.backoff_initial
            self._next_attempt = now
        if self.state != LinkState.UP and now >= self._next_attempt:
            self.open(now)
        elif now - self.last_tx >= self.keepalive_period:
            self.send(p.ack(), now)
            self.stats.count('keepalives')
        return packets

    def _read(self, now: float) -> list[p.Packet]:
        packets: list[p.Packet] = []
        if self.sock is None:  # closed
            return packets
        for _ in range(MAX_DATAGRAMS_PER_POLL):
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ICMP port unreachable etc.: the robot is not there
                self.stats.count('receive_errors')
                break
            if addr[:2] != self.address:
                self.stats.count('foreign_datagrams')
                continue
            self.stats.count('datagrams_in')
            packets += self.decoder.feed(data)
        return packets

    def pop_events(self) -> list[tuple[float, str]]:
        events, self.events = self.events, []
        return events

"""The socket shell of the AR.Drone link: protocol → session → **link** → driver → node
(docs/protocols/ardrone2.md §1.1, §2.6, §3.2).

:class:`ArdroneLink` is an :class:`~ardrone_driver.session.ArdroneSession` (bring-up, AT
numbering, watchdog and keep-alive timing, navdata bookkeeping: all of its state and commands)
plus what needs the operating system: a clock and two non-blocking UDP sockets, bound on
``local_ip`` and ``connect()``-ed to the drone's AT and navdata ports. It owns no thread. The
owner calls :meth:`ArdroneLink.poll` (drain navdata into the session) and
:meth:`ArdroneLink.tick` (send what the session says is due) from timers; neither ever blocks.

``transport(port, data)`` given instead of sockets makes the same link run without a network
(lock-step tests, fuzzing): every datagram the session produces goes to it.
"""

from __future__ import annotations

import errno
import socket
import time
from typing import Callable

from . import navdata as nd
from .session import NAVDATA_WAKEUP, ArdroneSession, Datagram, LinkConfig, LinkPhase, LinkPort, LinkStats

__all__ = ['NAVDATA_WAKEUP', 'ArdroneLink', 'Datagram', 'LinkConfig', 'LinkPhase', 'LinkPort', 'LinkStats']

# Send errors that mean "not now" (no route yet, buffer full, an ICMP from an earlier send): counted.
TRANSIENT_SEND_ERRORS = (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED, errno.ENETUNREACH, errno.EHOSTUNREACH)


class ArdroneLink(ArdroneSession):
    """Non-blocking AT/navdata client over UDP (module docstring). ``clock`` is injectable for
    tests (monotonic seconds)."""

    def __init__(
        self,
        config: LinkConfig,
        clock: Callable[[], float] = time.monotonic,
        transport: Callable[[str, bytes], None] | None = None,
    ):
        """Validate ``config`` (one-line ValueError); no socket is opened before :meth:`open`."""
        super().__init__(config)
        self.clock = clock
        self.transport = transport
        self._sockets: dict[LinkPort, socket.socket] = {}
        self._unconnected: set[LinkPort] = set()  # sockets not (yet) connected to the drone

    # --- sockets -------------------------------------------------------------------------------

    @property
    def at_sock(self) -> socket.socket | None:
        return self._sockets.get(LinkPort.AT)

    @property
    def nav_sock(self) -> socket.socket | None:
        return self._sockets.get(LinkPort.NAVDATA)

    @property
    def unconnected(self) -> frozenset[LinkPort]:
        """The ports whose socket is not connected to the drone (no route when last tried)."""
        return frozenset(self._unconnected)

    @property
    def is_open(self) -> bool:
        return bool(self._sockets) or (self.transport is not None and self.phase != LinkPhase.CLOSED)

    def open(self) -> None:
        """Open both sockets, connected to the drone's ports, and send the first wake-up; raises
        OSError when a socket cannot be created or bound."""
        if self.transport is None:
            for port in (LinkPort.AT, LinkPort.NAVDATA):
                self._sockets[port] = self._udp_socket(port)
        self.retrigger()

    def retrigger(self) -> None:
        """Start a new session now: connect the sockets that have no route yet and send the
        wake-up (the session restarts the AT numbering at 1)."""
        self._send(self.start(self.clock()))

    def close(self) -> None:
        """Close the sockets and the session (CLOSED, link down)."""
        for sock in self._sockets.values():
            sock.close()
        self._sockets.clear()
        self._unconnected.clear()
        self.stop()

    def _port_number(self, port: LinkPort) -> int:
        return self.config.at_port if port == LinkPort.AT else self.config.navdata_port

    def _udp_socket(self, port: LinkPort) -> socket.socket:
        """A non-blocking UDP socket, connected to the drone's ``port`` when a route exists."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setblocking(False)
            sock.bind((self.config.local_ip, 0))
        except OSError:
            sock.close()
            raise
        self._connect(sock, port)
        return sock

    def _connect(self, sock: socket.socket, port: LinkPort) -> bool:
        """connect() ``sock`` to the drone: the kernel then discards datagrams from any other
        source, so a foreign flood cannot crowd the drone's datagrams out of the receive queue.
        Without a route yet (not on the drone's Wi-Fi) the socket stays unconnected, the session's
        address filter applies, and the next re-trigger tries again."""
        try:
            sock.connect((self.config.drone_ip, self._port_number(port)))
        except OSError:
            self._unconnected.add(port)
            return False
        self._unconnected.discard(port)
        return True

    def _send(self, datagram: Datagram) -> bool:
        """Send one datagram of the session; False when the socket refused it for now (counted)."""
        if self.transport is not None:
            self.transport(str(datagram.port), datagram.data)
            return True
        sock = self._sockets.get(datagram.port)
        if sock is None:
            return False
        if datagram.data == NAVDATA_WAKEUP:  # a (re-)trigger: maybe there is a route now
            for port in sorted(self._unconnected):
                self._connect(self._sockets[port], port)
        try:
            if datagram.port in self._unconnected:
                sock.sendto(datagram.data, (self.config.drone_ip, self._port_number(datagram.port)))
            else:
                sock.send(datagram.data)  # connected to the drone's port
            return True
        except OSError as exc:
            if exc.errno not in TRANSIENT_SEND_ERRORS:
                raise
            self.stats.count('send_errors')
            return False

    # --- timers ----------------------------------------------------------------------------------

    def navdata_age(self, now: float | None = None) -> float:
        """Seconds since the last accepted navdata at ``now`` (default: the link's clock)."""
        return super().navdata_age(self.clock() if now is None else now)

    def poll(self, max_packets: int = 64) -> list[nd.Navdata]:
        """Drain the navdata socket (at most ``max_packets`` datagrams); returns the packets the
        session accepted, in arrival order."""
        accepted: list[nd.Navdata] = []
        sock = self.nav_sock
        if sock is None:
            return accepted
        for _ in range(max_packets):
            try:
                data, addr = sock.recvfrom(8192)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # ICMP from a previous send to a closed port
                continue
            packet = self.handle_navdata(data, addr, self.clock())
            if packet is not None:
                accepted.append(packet)
        return accepted

    def tick(self, now: float | None = None, force: bool = False) -> bytes | None:
        """Send what the session says is due at ``now`` (default: the clock): a re-trigger after a
        navdata timeout, the periodic command datagram (at once with ``force``). Returns the AT
        bytes sent, None when no command datagram was due or the link is not open."""
        if not self.is_open:
            return None
        now = self.clock() if now is None else now
        commands = []
        for datagram in self.outgoing(now, force):
            sent = self._send(datagram)
            if datagram.port == LinkPort.AT:
                commands.append(datagram.data)
                if sent:
                    self.stats.count('datagrams_sent')
        return b''.join(commands) if commands else None

"""``x80sv_emulator``: a standalone UDP program that behaves like the X80SV behind its WiFi module.

It binds ``--host:--port`` (default 127.0.0.1:10001), waits for the host's first datagram (the
WiFi module's UDP mode learns its peer that way, spec §1), then streams motor, standard and
custom sensor packets at ``--rate`` Hz to the source address of the most recent host datagram,
one packet per datagram, and executes motor commands on the quad_sim ground robot in
``--world``. Each direction of the session goes through a seeded
:class:`robot_common.impairment.ImpairmentQueue` (delay, jitter, loss, duplication, reordering,
corruption; the same options as ``ardrone_emulator``: unprefixed for the robot→host packets,
``--command-`` for the host→robot commands). Protocol errors received are logged (at most once a second). Prints a
``ready`` line once bound; exits 0 on SIGINT/SIGTERM. No ROS needed.

One session at a time, like test equipment that stands for one robot: the first host to send
(or the one fixed by ``--peer``) is the peer; the socket is then ``connect()``-ed to it, so the
kernel discards datagrams from anyone else before they cost any work. Datagrams from other
senders that still arrive (before the session starts, or while it is open to a new host) are
counted and ignored: they never reach the board, never move the wheels and never redirect the
stream. Without ``--peer`` a session ends after ``--session-timeout`` s without a datagram from its
peer (a host that reconnects comes from a new port); the socket is then re-bound unconnected and
the next sender becomes the peer.

Exit codes: 2 for a bad argument (one usage line), 1 for a start-up failure (missing or invalid
world or config file, port in use), 0 after SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import math
import select
import signal
import socket
import sys
import time

import yaml
from quad_sim.ground_sim import GroundRobotSim
from quad_sim.world import World
from robot_common.impairment import ImpairmentQueue, add_impairment_arguments, impairments_from_args
from robot_common.robot_config import load_robot_config

from .robot_emulator import EmulatedPMS5005


def parse_start(text: str):
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'--start must be x,y,yaw, got {text!r}') from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'--start must be three finite numbers x,y,yaw, got {text!r}')
    return tuple(values)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None


def port_number(text: str) -> int:
    """A UDP port 0…65535 (0: any free port)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a port number') from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f'port {value} outside 0…65535')
    return value


def positive_seconds(text: str) -> float:
    """A finite duration > 0 [s] (rejects nan, inf, 0 and negatives)."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f'{text!r} is not a positive, finite number of seconds')
    return value


def non_negative_seconds(text: str) -> float:
    value = _number(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f'{text!r} is not a finite number of seconds >= 0')
    return value


def stream_rate(text: str) -> float:
    value = _number(text)
    if not (math.isfinite(value) and 0.0 < value <= 200.0):
        raise argparse.ArgumentTypeError(f'rate must be in (0, 200] Hz, got {text!r}')
    return value


def peer_address(text: str) -> tuple:
    """``HOST:PORT`` of the only host the emulator serves."""
    host, sep, port_text = text.rpartition(':')
    if not sep or not host:
        raise argparse.ArgumentTypeError(f'--peer must be HOST:PORT, got {text!r}')
    port = port_number(port_text)
    if port == 0:
        raise argparse.ArgumentTypeError('--peer needs the port the host sends from, not 0')
    try:
        return socket.gethostbyname(host), port
    except OSError:
        raise argparse.ArgumentTypeError(f'--peer: cannot resolve host {host!r}') from None


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='x80sv_emulator', description=__doc__.split('\n\n')[0])
    ap.add_argument('--host', default='127.0.0.1', help='address to bind (default 127.0.0.1)')
    ap.add_argument('--port', type=port_number, default=10001, help='UDP port (default 10001, the PMS5005 port)')
    ap.add_argument('--world', help='world file (docs/architecture.md §3.5); default: an empty world')
    ap.add_argument('--start', type=parse_start, default=(0.0, 0.0, 0.0), help='start pose x,y,yaw')
    ap.add_argument('--config', help='robot parameter file (default: robot_common config/x80sv.yaml)')
    ap.add_argument('--rate', type=stream_rate, default=20.0, help='sensor streaming rate [Hz] (default 20)')
    ap.add_argument('--seed', type=int, default=0, help='seed of sensor noise and impairments')
    ap.add_argument(
        '--strict-modes',
        action='store_true',
        help='ignore motion commands that do not match the channel control mode (manual boot default PWM)',
    )
    ap.add_argument(
        '--command-timeout',
        type=positive_seconds,
        default=None,
        help='stop the wheels after this many seconds without host traffic (default: never)',
    )
    ap.add_argument(
        '--peer',
        type=peer_address,
        default=None,
        metavar='HOST:PORT',
        help='serve only this host address (default: the first host to send)',
    )
    ap.add_argument(
        '--session-timeout',
        type=positive_seconds,
        default=2.0,
        help='without --peer: a session ends after this many seconds without a datagram '
        'from its host, and the next sender becomes the peer (default 2, COMM_LOST_TH)',
    )
    ap.add_argument('--no-sensor-noise', action='store_true', help='noise-free range readings')
    add_impairment_arguments(ap, 'sensor packets', aliases={'--rx-loss': 'command_loss'})
    return ap


CATCH_UP = 0.5  # s: stream periods missed by less than this are made up


class EmulatorServer:
    """The UDP side: one socket, the emulated board, the two impairment queues and the clock."""

    def __init__(self, args: argparse.Namespace):
        if not (math.isfinite(args.rate) and 0.0 < args.rate <= 200.0):
            raise ValueError(f'--rate must be in (0, 200] Hz, got {args.rate}')
        config = load_config(args.config)
        world = World.load(args.world) if args.world else World()
        sim = GroundRobotSim(
            world, config, start=args.start, seed=args.seed, step=0.002, sensor_noise=not args.no_sensor_noise
        )
        self.robot = EmulatedPMS5005(sim, strict_modes=args.strict_modes, command_timeout=args.command_timeout)
        commands, stream = impairments_from_args(args)
        self.inbound = ImpairmentQueue(commands, seed=f'{args.seed}:commands')  # host → robot
        self.out = ImpairmentQueue(stream, seed=f'{args.seed}:sensors')  # robot → host
        self.period = 1.0 / args.rate
        self.fixed_peer = getattr(args, 'peer', None)
        self.session_timeout = getattr(args, 'session_timeout', 2.0)
        self.sock = self._open_socket((args.host, args.port))
        self.address = self.sock.getsockname()
        self.peer: tuple | None = None  # the session's host: streams go there
        self.peer_last_rx = -math.inf  # emulator time of its last datagram
        self.connected = False  # socket connect()-ed to the peer
        self.foreign_datagrams = 0  # datagrams from other senders, ignored
        self.last_foreign: tuple | None = None
        self.socket_errors = 0
        self.stop = False
        self._logged_errors: dict = {}
        self._next_log = 0.0
        self._logged_foreign = 0
        self._next_io_log = 0.0
        self.start_clock(0.0)

    @staticmethod
    def _open_socket(address) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(address)
        except OSError:
            sock.close()
            raise
        sock.setblocking(False)
        return sock

    def _connect(self, peer):
        try:
            self.sock.connect(peer)
            self.connected = True
        except OSError as exc:
            self._io_error(f'cannot connect to {peer[0]}:{peer[1]}: {exc}')

    def _expire_session(self, now: float):
        """Without --peer: a silent peer's session ends; listen for any host again (re-bind
        unconnected). Streams keep going to the old peer until another host takes over."""
        if (
            self.fixed_peer is not None
            or not self.connected
            or self.peer is None
            or now - self.peer_last_rx <= self.session_timeout
        ):
            return
        self.sock.close()  # a connected UDP socket cannot be disconnected portably: re-bind
        self.sock = self._open_socket(self.address)
        self.connected = False
        assert self.peer is not None  # connected implies a peer
        print(
            f'x80sv_emulator: session of {self.peer[0]}:{self.peer[1]} timed out after '
            f'{self.session_timeout} s of silence; waiting for a host',
            flush=True,
        )

    def run(self):
        """Serve in real time until :attr:`stop` is set (by SIGINT/SIGTERM in :func:`main`)."""
        self.start_clock(time.monotonic())
        while not self.stop:
            now = time.monotonic()
            releases = [t for t in (self.out.next_release(), self.inbound.next_release()) if t is not None]
            wake = min(self._next_stream, now + 0.01, *releases)
            try:
                select.select([self.sock], [], [], max(0.0, wake - now))
            except InterruptedError:
                continue
            self.service(time.monotonic())
        self.sock.close()

    def start_clock(self, now: float):
        self._last = now
        self._next_stream = now

    def service(self, now: float):
        """Everything due at ``now``: physics, host datagrams, sensor streaming, delayed sends."""
        self.robot.step(max(0.0, now - self._last))
        self._last = now
        self._expire_session(now)
        self._receive(now)
        for data, _meta in self.inbound.pop_due(now):
            for reply in self.robot.receive(data):
                self.out.push(now, reply)
        if self.peer is not None and now >= self._next_stream:
            for frame in self.robot.stream_packets():
                self.out.push(now, frame)
            self._next_stream += self.period
            # a robot streams at a fixed rate: after a short stall of this process (a busy host)
            # the missed periods are sent at once; only after a long one (a suspended process)
            # the schedule restarts from now
            if self._next_stream < now - CATCH_UP:
                self._next_stream = now + self.period
        for datagram, _meta in self.out.pop_due(now):
            self._send(datagram)
        self._log_errors(now)

    def _receive(self, now: float):
        for _ in range(64):
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # e.g. ICMP port unreachable from a closed host socket
                self._io_error(f'receive error: {exc}')
                return
            if not self._accept(addr, now):
                self.foreign_datagrams += 1
                self.last_foreign = addr
                continue
            self.inbound.push(now, data)  # the session's commands cross the impaired radio

    def _accept(self, addr, now: float) -> bool:
        """Whether a datagram from ``addr`` belongs to the session (starting one if none is open)."""
        addr = addr[:2]
        if addr == self.peer:
            self.peer_last_rx = now
            if not self.connected:
                self._connect(addr)
            return True
        if self.fixed_peer is not None and addr != self.fixed_peer:
            return False
        if self.peer is not None and self.fixed_peer is None and now - self.peer_last_rx <= self.session_timeout:
            return False
        print(f'x80sv_emulator: host {addr[0]}:{addr[1]} connected', flush=True)
        self.peer = addr
        self.peer_last_rx = now
        self._connect(addr)
        return True

    def _send(self, datagram: bytes):
        try:
            if self.connected:
                self.sock.send(datagram)
            elif self.peer is not None:
                self.sock.sendto(datagram, self.peer)
        except OSError as exc:
            self._io_error(f'send error: {exc}')

    def _io_error(self, text: str):
        """Socket errors are counted and printed at most once a second (a closed host socket makes
        every send fail with ICMP port unreachable)."""
        self.socket_errors += 1
        now = time.monotonic()
        if now >= self._next_io_log:
            print(f'x80sv_emulator: {text} ({self.socket_errors} socket errors so far)', file=sys.stderr, flush=True)
            self._next_io_log = now + 1.0

    def _log_errors(self, now: float):
        for event in self.robot.events:
            print(f'x80sv_emulator: {event}', flush=True)
        self.robot.events.clear()
        if now < self._next_log:
            return
        if self.foreign_datagrams != self._logged_foreign:
            host, port = self.last_foreign or ('?', 0)
            print(
                f'x80sv_emulator: ignored {self.foreign_datagrams - self._logged_foreign} datagram(s) from '
                f'other senders (last {host}:{port}; total {self.foreign_datagrams})',
                flush=True,
            )
            self._logged_foreign = self.foreign_datagrams
            self._next_log = now + 1.0
        errors = self.robot.protocol_errors
        if errors != self._logged_errors:
            new = {
                k: v - self._logged_errors.get(k, 0) for k, v in errors.items() if v != self._logged_errors.get(k, 0)
            }
            detail = f'; last: {self.robot.last_error}' if self.robot.last_error else ''
            print(f'x80sv_emulator: protocol errors received: {new} (totals {errors}){detail}', flush=True)
            self._logged_errors = dict(errors)
            self._next_log = now + 1.0


def load_config(path):
    """The robot parameter file (default: robot_common's config/x80sv.yaml); raises ValueError with
    one line naming the file for anything that is not a valid robot description."""
    try:
        return load_robot_config(path) if path else load_robot_config()
    except FileNotFoundError:
        raise
    except yaml.YAMLError as exc:
        raise ValueError(f'--config {path}: not valid YAML ({str(exc).splitlines()[0]})') from None
    except UnicodeDecodeError:
        raise ValueError(f'--config {path}: not a text (UTF-8) file') from None
    except (ValueError, TypeError, AttributeError, KeyError, IndexError) as exc:
        raise ValueError(f'--config {path}: not a robot parameter file: {exc}') from None


def main(argv=None) -> int:
    # A stop requested while the emulator is still being built is a clean stop, not a traceback.
    early_stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: early_stop.append(signum))
    args = build_parser().parse_args(argv)
    try:
        server = EmulatorServer(args)
    except (ValueError, FileNotFoundError) as exc:  # a bad option value, a missing or bad file: usage error
        print(f'x80sv_emulator: error: {exc}', file=sys.stderr, flush=True)
        return 2
    except OSError as exc:  # the OS refused a socket or a file: run-time error
        print(f'x80sv_emulator: error: {exc}', file=sys.stderr, flush=True)
        return 1
    if early_stop:
        server.stop = True

    def request_stop(_signum, _frame):
        server.stop = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    host, port = server.address
    print(
        f'x80sv_emulator ready on {host}:{port} (world {args.world or "empty"}, start {args.start}, '
        f'rate {args.rate} Hz, loss {args.loss})',
        flush=True,
    )
    try:
        server.run()
    except OSError as exc:  # e.g. the port was taken while re-binding after a session
        print(f'x80sv_emulator: error: {exc}', file=sys.stderr, flush=True)
        return 1
    print('x80sv_emulator: stopped', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""``ardrone_emulator``: a standalone program (no ROS) that behaves like an AR.Drone 2.0 on the network.

It binds UDP 5556 (AT commands) and 5554 (navdata), and listens on TCP 5555 (video, accepted but
silent) and 5559 (control: configuration dump after ``AT*CTRL=n,4,0``) on a loopback address,
implements the drone's side of the handshake (:mod:`ardrone_driver.drone_protocol`) on quad_sim's
``DroneSimulator`` (preset ardrone2), and can degrade the link and the airframe: each direction
goes through a seeded :class:`robot_common.impairment.ImpairmentQueue` (delay, jitter, loss,
duplication, reordering, corruption; the same options as ``x80sv_emulator``: unprefixed for
navdata, ``--command-`` for AT commands), and payload steps serve the altitude experiments.

``--preset dissertation`` sets the round-trip delay the dissertation identified on the real drone,
0.37 s (§7: 0.374 s analytically, 0.368 s experimentally), split evenly: 0.185 s on commands and
0.185 s on navdata (only the loop total was measured).

Like the drone it stands for, it serves one session: the first sender (or the host fixed by
``--peer``) until it has been silent for ``--com-lost`` seconds. Datagrams from anyone else are
counted and ignored (no AT sequence number, no navdata redirection from a stranger), and once the
session's ports are known both UDP sockets are ``connect()``-ed to them so that the kernel discards
a foreign flood before it can crowd the session's datagrams out of the receive queue. Each wake-up
reads a bounded number of datagrams, so a flood cannot starve the navdata loop.

Prints one ``ready`` line with the bound ports; exits 0 on SIGINT/SIGTERM, 2 on a bad argument
(one line), 1 when a port cannot be bound.
"""

from __future__ import annotations

import argparse
import math
import selectors
import signal
import socket
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass, field

from robot_common.keywords import dataclass_from
from robot_common.impairment import Impairment, ImpairmentQueue, add_impairment_arguments, impairments_from_args

from .drone_protocol import DroneProtocol, ProtocolTimings

MAX_DATAGRAMS_PER_WAKE = 64  # per socket and loop turn: bounded work whatever arrives

PRESETS = {
    'none': dict(command_delay=0.0, navdata_delay=0.0),
    'dissertation': dict(command_delay=0.185, navdata_delay=0.185),
}


class SessionGate:
    """Which sender the emulated drone serves (socket-free; the emulator asks it per datagram).

    The session is a host plus one source port per drone port ('at', 'navdata'), learnt from the
    first datagram of each; ``peer_host`` fixes the host. A session silent for ``timeout`` seconds
    ends (the drone drops a client it no longer hears) and the next sender starts a new one.
    Everything else is counted in ``foreign`` by port and ignored.
    """

    def __init__(self, timeout: float, peer_host: str | None = None):
        if not (math.isfinite(timeout) and timeout > 0):
            raise ValueError(f'session timeout must be positive, got {timeout}')
        self.timeout = timeout
        self.peer_host = peer_host
        self.host: str | None = None
        self.peers: dict[str, tuple] = {}
        self.last_seen: float | None = None
        self.foreign: Counter = Counter()
        self.sessions = 0

    def admit(self, port: str, addr: tuple, now: float) -> bool:
        """True when the datagram from ``addr`` on drone port ``port`` belongs to the session."""
        self.expire(now)
        source = (addr[0], addr[1])
        if self.host is None:
            if self.peer_host is not None and addr[0] != self.peer_host:
                self.foreign[port] += 1
                return False
            self.host = addr[0]
            self.sessions += 1
        known = self.peers.get(port)
        if addr[0] != self.host or (known is not None and known != source):
            self.foreign[port] += 1
            return False
        self.peers[port] = source
        self.last_seen = now
        return True

    def expire(self, now: float) -> bool:
        """End a session silent for longer than ``timeout``; returns True when one ended."""
        if self.host is not None and self.last_seen is not None and now - self.last_seen > self.timeout:
            self.host, self.peers, self.last_seen = None, {}, None
            return True
        return False


@dataclass
class EmulatorConfig:
    host: str = '127.0.0.1'
    at_port: int = 5556
    navdata_port: int = 5554
    video_port: int = 5555
    control_port: int = 5559
    commands: Impairment = field(default_factory=Impairment)  # host → drone (AT datagrams)
    navdata: Impairment = field(default_factory=Impairment)  # drone → host (navdata)
    payload_steps: tuple = ()  # ((seconds after first take-off, kg added), ...)
    timings: ProtocolTimings = field(default_factory=ProtocolTimings)
    model: str = 'nonlinear'
    noise_std: float = 0.0
    seed: int = 0
    gps_block_216: bool = False
    verbose: bool = True
    peer: str | None = None  # serve only this host (default: the first sender)

    def validate(self) -> None:
        """Raise ValueError (one line) for anything the emulator cannot run with."""
        for name, host in (('--host', self.host), ('--peer', self.peer)):
            if host is None:
                continue
            try:
                octets = socket.inet_aton(host)
            except OSError:
                octets = b''
            if host.count('.') != 3 or octets[:1] != b'\x7f':
                raise ValueError(
                    f'{name} must be a loopback address (127.0.0.0/8), got {host}: '
                    'the emulator binds loopback addresses only'
                )
        for name in ('at_port', 'navdata_port', 'video_port', 'control_port'):
            port = getattr(self, name)
            if not 0 <= port <= 65535:
                raise ValueError(f'--{name.replace("_", "-")} must lie in 0..65535, got {port}')
        for name, impairment in (('commands', self.commands), ('navdata', self.navdata)):
            if not isinstance(impairment, Impairment):
                raise ValueError(f'{name} must be an Impairment, got {type(impairment).__name__}')
        total = 0.0
        for t, kg in sorted(self.payload_steps):
            if not (math.isfinite(t) and t >= 0.0 and math.isfinite(kg)):
                raise ValueError(f'bad payload step {t}:{kg}: time >= 0 and mass must be finite')
            total += kg
            if total < 0.0:
                raise ValueError(f'payload step {t}:{kg} leaves a negative payload ({total:g} kg)')
        tm = self.timings
        for name in ('watchdog_bit', 'watchdog_hover', 'com_lost'):
            value = getattr(tm, name)
            if not (math.isfinite(value) and 0.0 < value <= 60.0):
                raise ValueError(f'--{name.replace("_", "-")} must lie in (0, 60] s, got {value}')
        if not tm.watchdog_bit <= tm.watchdog_hover <= tm.com_lost:
            raise ValueError('the watchdog times must satisfy --watchdog-bit <= --watchdog-hover <= --com-lost')
        for name in ('demo_rate', 'full_rate'):
            value = getattr(tm, name)
            if not (math.isfinite(value) and 0.5 <= value <= 1000.0):
                raise ValueError(f'--{name.replace("_", "-")} must lie in [0.5, 1000] Hz, got {value}')
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0.0):
            raise ValueError(f'--noise-std must be finite and >= 0, got {self.noise_std}')


class DroneEmulator:
    """Sockets + event loop around :class:`DroneProtocol`. ``run()`` blocks until ``stop()``."""

    def __init__(self, config: EmulatorConfig, protocol: DroneProtocol | None = None):
        config.validate()
        self.config = config
        if protocol is None:
            from quad_sim.drone_sim import DroneSimulator

            from .drone_protocol import SIM_EULER_MAX, SIM_VZ_MAX, SIM_YAW_MAX

            sim = DroneSimulator(
                preset='ardrone2',
                model=config.model,
                noise_std=config.noise_std,
                seed=config.seed,
                euler_angle_max=SIM_EULER_MAX,
                control_vz_max=SIM_VZ_MAX,
                control_yaw=SIM_YAW_MAX,
            )
            protocol = DroneProtocol(sim, config.timings, gps_block_216=config.gps_block_216)
        self.protocol = protocol
        self.command_line = ImpairmentQueue(config.commands, seed=f'{config.seed}:commands')
        self.navdata_line = ImpairmentQueue(config.navdata, seed=f'{config.seed}:navdata')
        self._payload_steps = sorted(config.payload_steps)
        self._stop = threading.Event()
        self.selector = selectors.DefaultSelector()
        self.navdata_client: tuple | None = None
        self.control_clients: list[socket.socket] = []
        self.video_clients: list[socket.socket] = []
        self.session = SessionGate(config.timings.com_lost, config.peer)
        self._connected: dict[str, tuple] = {}
        self._bind()

    @property
    def foreign_datagrams(self) -> int:
        """Datagrams from senders outside the session that reached the emulator (and were ignored)."""
        return sum(self.session.foreign.values())

    # --- sockets -------------------------------------------------------------------------------

    def _bind(self) -> None:
        host = self.config.host
        self.at_sock = self._udp(self.config.at_port)
        self.nav_sock = self._udp(self.config.navdata_port)
        self.video_listener = self._tcp_listener(host, self.config.video_port)
        self.control_listener = self._tcp_listener(host, self.config.control_port)
        self.selector.register(self.at_sock, selectors.EVENT_READ, self._on_at)
        self.selector.register(self.nav_sock, selectors.EVENT_READ, self._on_navdata_port)
        self.selector.register(self.video_listener, selectors.EVENT_READ, self._on_accept_video)
        self.selector.register(self.control_listener, selectors.EVENT_READ, self._on_accept_control)

    def _udp(self, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((self.config.host, port))
        sock.setblocking(False)
        return sock

    def _follow_session(self) -> None:
        """connect() each UDP socket to its session peer once known; a fresh unconnected socket on
        the same port when the session ends (the only way to undo a UDP connect portably)."""
        for name, attr, handler in (('at', 'at_sock', self._on_at), ('navdata', 'nav_sock', self._on_navdata_port)):
            peer = self.session.peers.get(name)
            if peer == self._connected.get(name):
                continue
            old = getattr(self, attr)
            if peer is None:
                port = old.getsockname()[1]
                self.selector.unregister(old)
                old.close()
                new = self._udp(port)
                setattr(self, attr, new)
                self.selector.register(new, selectors.EVENT_READ, handler)
                self._connected.pop(name, None)
            else:
                old.connect(peer)
                self._connected[name] = peer

    @staticmethod
    def _tcp_listener(host: str, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(4)
        sock.setblocking(False)
        return sock

    @property
    def ports(self) -> dict:
        return {
            'at': self.at_sock.getsockname()[1],
            'navdata': self.nav_sock.getsockname()[1],
            'video': self.video_listener.getsockname()[1],
            'control': self.control_listener.getsockname()[1],
        }

    def close(self) -> None:
        for sock in [
            self.at_sock,
            self.nav_sock,
            self.video_listener,
            self.control_listener,
            *self.control_clients,
            *self.video_clients,
        ]:
            try:
                self.selector.unregister(sock)
            except (KeyError, ValueError):
                pass
            sock.close()
        self.selector.close()

    def _on_at(self, sock, now):
        for data, _addr in self._receive_session(sock, 'at', now):
            self.command_line.push(now, data)

    def _on_navdata_port(self, sock, now):
        for _data, addr in self._receive_session(sock, 'navdata', now):
            self.navdata_client = addr  # the session's navdata socket (§1)
            self.protocol.navdata_trigger(now)

    def _receive_session(self, sock: socket.socket, port: str, now: float) -> list[tuple[bytes, tuple]]:
        """The session's datagrams waiting on ``sock`` (at most MAX_DATAGRAMS_PER_WAKE read);
        the others are counted by the session gate and dropped."""
        admitted = []
        for _ in range(MAX_DATAGRAMS_PER_WAKE):
            try:
                data, addr = sock.recvfrom(4096)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:
                continue
            if self.session.admit(port, addr, now):
                admitted.append((data, addr))
        return admitted

    def _on_accept_video(self, sock, now):
        self._accept(sock, self.video_clients)

    def _on_accept_control(self, sock, now):
        self._accept(sock, self.control_clients)

    def _accept(self, listener, clients):
        try:
            conn, _ = listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        conn.setblocking(False)
        clients.append(conn)
        self.selector.register(conn, selectors.EVENT_READ, lambda s, now, c=clients: self._on_tcp_data(s, c))

    def _on_tcp_data(self, sock, clients):
        try:
            data = sock.recv(4096)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b''
        if not data:
            self.selector.unregister(sock)
            clients.remove(sock)
            sock.close()

    # --- loop ----------------------------------------------------------------------------------

    def stop(self) -> None:
        self._stop.set()

    def log(self, text: str) -> None:
        if self.config.verbose:
            print(f'[ardrone_emulator] {text}', flush=True)

    def run(self) -> None:
        proto = self.protocol
        last = time.monotonic()
        next_navdata = last
        takeoff_time = None
        while not self._stop.is_set():
            now = time.monotonic()
            wake = [next_navdata, now + 0.005]
            for line in (self.command_line, self.navdata_line):
                release = line.next_release()
                if release is not None:
                    wake.append(release)
            timeout = max(0.0, min(wake) - now)
            for key, _mask in self.selector.select(timeout):
                key.data(key.fileobj, time.monotonic())
            now = time.monotonic()
            if self.session.expire(now):
                self.navdata_client = None
                self.log(
                    'session ended: no datagram from the client for '
                    f'{self.session.timeout:g} s; the next sender starts a new one'
                )
            self._follow_session()
            for data, _meta in self.command_line.pop_due(now):
                proto.handle_datagram(data, now)
            if takeoff_time is None and proto.stats.takeoffs:
                takeoff_time = now
            if takeoff_time is not None:
                while self._payload_steps and now - takeoff_time >= self._payload_steps[0][0]:
                    _t, kg = self._payload_steps.pop(0)
                    proto.sim.add_payload(kg)
                    self.log(f'payload step {kg:+.3f} kg (total {proto.sim.payload_mass:.3f} kg)')
            proto.advance(min(0.1, now - last), now)
            last = now
            if now >= next_navdata:
                if proto.streaming and self.navdata_client is not None:
                    self.navdata_line.push(now, proto.build_navdata(), self.navdata_client)
                next_navdata = max(next_navdata + 1.0 / proto.navdata_rate, now - 0.05)
            for packet, addr in self.navdata_line.pop_due(now):
                if addr != self.session.peers.get('navdata'):
                    continue  # queued for a session that has ended
                try:
                    self.nav_sock.sendto(packet, addr)
                except OSError:
                    pass
            if proto.ctrl4_requests:
                proto.ctrl4_requests = 0
                self._send_configuration()
            for event in proto.events:
                self.log(event)
            proto.events.clear()

    def _send_configuration(self) -> None:
        text = self.protocol.configuration_text()
        for conn in list(self.control_clients):
            try:
                conn.sendall(text)
            except OSError:
                pass

    def start_thread(self) -> threading.Thread:
        thread = threading.Thread(target=self.run, name='ardrone_emulator', daemon=True)
        thread.start()
        return thread


def _payload_step(text: str) -> tuple[float, float]:
    try:
        t, kg = text.split(':')
        return float(t), float(kg)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f'payload step must be SECONDS:KG, got {text!r}') from exc


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f'a port is 0..65535 (0 = any free port), got {text!r}')
    return port


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f'a positive number of seconds, got {text!r}')
    return value


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        """One line and exit 2 (no usage block): the line names the program and the problem."""
        self.exit(2, f'{self.prog}: error: {message}\n')


def parse_args(argv=None) -> EmulatorConfig:
    """Parse the command line; exits 2 with one line on a bad argument (argparse's convention)."""
    p = _Parser(prog='ardrone_emulator', description=__doc__.split('\n\n')[0])
    p.add_argument('--host', default='127.0.0.1', help='loopback address to bind (127.0.0.0/8)')
    p.add_argument(
        '--peer',
        default=None,
        help='serve only this host (127.0.0.0/8); default: the first sender, until silent for --com-lost',
    )
    p.add_argument('--at-port', type=_port, default=5556)
    p.add_argument('--navdata-port', type=_port, default=5554)
    p.add_argument('--video-port', type=_port, default=5555)
    p.add_argument('--control-port', type=_port, default=5559)
    p.add_argument(
        '--preset', choices=sorted(PRESETS), default='none', help='dissertation = 0.185 s each way, 0.37 s round trip'
    )
    p.add_argument(
        '--payload-step',
        type=_payload_step,
        action='append',
        default=[],
        metavar='SECONDS:KG',
        help='add KG of payload SECONDS after the first take-off (repeatable)',
    )
    p.add_argument('--model', default='nonlinear', help='quad_sim DroneSimulator model')
    p.add_argument('--noise-std', type=float, default=0.0, help='sonar noise standard deviation [m]')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--watchdog-bit', type=_seconds, default=0.05, help='idle time before state bit 30 [s]')
    p.add_argument('--watchdog-hover', type=_seconds, default=0.25, help='idle time before hovering [s]')
    p.add_argument(
        '--com-lost',
        type=_seconds,
        default=2.0,
        help='idle time before com lost + landing, also the session timeout [s]',
    )
    p.add_argument('--demo-rate', type=float, default=15.0)
    p.add_argument('--full-rate', type=float, default=200.0)
    p.add_argument(
        '--gps-block-216',
        action='store_true',
        help='send tag 27 as the 216-byte GPS block of firmware 2.4 instead of the SDK struct',
    )
    p.add_argument('--quiet', action='store_true')
    add_impairment_arguments(p, 'navdata', aliases={'--navdata-delay': 'delay', '--navdata-loss': 'loss'})
    a = p.parse_args(argv)
    preset = PRESETS[a.preset]
    commands, navdata = impairments_from_args(a, preset['command_delay'], preset['navdata_delay'])
    # host, peer, the ports, model, noise_std, seed and gps_block_216 are options of the field's name
    config = dataclass_from(
        EmulatorConfig,
        a,
        commands=commands,
        navdata=navdata,
        payload_steps=tuple(a.payload_step),
        timings=ProtocolTimings(a.watchdog_bit, a.watchdog_hover, a.com_lost, a.demo_rate, a.full_rate),
        verbose=not a.quiet,
    )
    try:
        config.validate()
    except ValueError as exc:
        p.error(str(exc))
    return config


def main(argv=None) -> int:
    # A stop requested while the emulator is still being built is a clean stop, not a traceback.
    early_stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: early_stop.append(signum))
    config = parse_args(argv)  # exits 2 with one line on a bad argument
    try:
        emulator = DroneEmulator(config)
    except (ValueError, FileNotFoundError) as exc:  # a bad option value, a missing or bad file: usage error
        print(f'ardrone_emulator: error: {exc}', file=sys.stderr)
        return 2
    except OSError as exc:  # the OS refused a socket or a file: run-time error
        print(f'ardrone_emulator: error: {exc}', file=sys.stderr)
        return 1
    if early_stop:
        emulator.close()
        print('ardrone_emulator stopped', flush=True)
        return 0
    signal.signal(signal.SIGINT, lambda *_: emulator.stop())
    signal.signal(signal.SIGTERM, lambda *_: emulator.stop())
    ports = emulator.ports
    print(
        f'ardrone_emulator ready on {config.host}: at={ports["at"]} navdata={ports["navdata"]} '
        f'video={ports["video"]} control={ports["control"]} command_delay={config.commands.delay} '
        f'navdata_delay={config.navdata.delay}',
        flush=True,
    )
    try:
        emulator.run()
    finally:
        emulator.close()
    print('ardrone_emulator stopped', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
